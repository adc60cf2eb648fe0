fn main() {
    // Order matters for GNU ld (each archive before the ones it uses); rust-lld
    // does not care, but the order below works for both.
    let dir =
        std::env::var("GLSLANG_LIB_DIR").unwrap_or_else(|_| "/usr/lib/x86_64-linux-gnu".into());
    println!("cargo:rerun-if-env-changed=GLSLANG_LIB_DIR");
    println!("cargo:rustc-link-search=native={dir}");
    for lib in [
        "glslang",
        "MachineIndependent",
        "GenericCodeGen",
        "OSDependent",
        "OGLCompiler",
        "SPIRV",
        "SPIRV-Tools-opt",
        "SPIRV-Tools",
    ] {
        println!("cargo:rustc-link-lib=static:-bundle={lib}");
    }
}
