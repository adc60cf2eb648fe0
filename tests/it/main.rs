//! marcher's integration tests, as modules of one test binary, so that the
//! suite builds and links once (a binary per file linked the whole program
//! twenty times). Each module is one area; `common` holds the helpers they
//! share. Run one area with `cargo test --test it golden::`.

mod check;
mod cli;
mod clips;
mod common;
mod docs_pictures;
mod effects;
mod files;
mod fuzz;
mod gallery;
mod golden;
mod hard;
mod layers;
mod method;
mod motion;
mod profile;
mod report;
mod scene_files;
mod sdf;
mod shading;
mod structure;
mod tiles;
mod trust;
mod tune;
mod viewer;
mod vulkan;
