//! The Vulkan layer itself: validation really counts errors, shaders
//! compile the same way at run time as at build time, timestamps work.

use crate::common;
use marcher::render::FromScene;

use ash::vk;
use marcher::interface::shaders as shader;
use marcher::render::Params;
use marcher::render::{CompiledScene, Renderer, DEFAULT_WORKGROUP};
use marcher::scene::Scene;
use marcher::vulkan::Device;

/// Guards the guard: a deliberate misuse must be counted, or "zero
/// validation errors" in every other test would mean nothing.
#[test]
fn validation_counts_a_deliberate_error() {
    let device = common::device();
    assert_eq!(device.instance.validation_errors(), 0);
    // A zero-sized buffer violates VUID-VkBufferCreateInfo-size-00912.
    let info = vk::BufferCreateInfo::default()
        .size(0)
        .usage(vk::BufferUsageFlags::UNIFORM_BUFFER);
    // SAFETY: deliberately invalid; lavapipe tolerates it and the handle,
    // if any, is destroyed at once.
    if let Ok(buffer) = unsafe { device.raw.create_buffer(&info, None) } {
        unsafe { device.raw.destroy_buffer(buffer, None) };
    }
    assert!(device.instance.validation_errors() > 0);
}

/// And synchronization validation is on with it: two writes of one buffer
/// with no barrier between them must be counted too, or "zero validation
/// errors" would say nothing about the frame's barriers.
#[test]
fn validation_counts_a_missing_barrier() {
    use marcher::vulkan::{Buffer, BufferDesc, Commands};
    let device = common::device();
    let buffer = Buffer::new(
        &device,
        &BufferDesc {
            name: "twice-written",
            size: 256,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: gpu_allocator::MemoryLocation::GpuOnly,
        },
    )
    .unwrap();
    let commands = Commands::new(&device, "hazard").unwrap();
    let cmd = commands.begin().unwrap();
    // SAFETY: deliberately unsynchronized, but harmless: both fill the
    // same buffer with constants.
    unsafe {
        device.raw.cmd_fill_buffer(cmd, buffer.raw, 0, 256, 1);
        device.raw.cmd_fill_buffer(cmd, buffer.raw, 0, 256, 2);
    }
    commands.submit_and_wait().unwrap();
    assert!(device.instance.validation_errors() > 0);
}

#[test]
fn run_time_compile_matches_build_time_spirv() {
    // build.rs compiled composite.comp against the stand-in scene; the run-time
    // path, given the same files, must produce the same words.
    let source = shader::source("composite.comp").unwrap();
    let stand_in = shader::source("build_scene.glsl").unwrap().to_string();
    let extra = vec![("scene.glsl".to_string(), stand_in)];
    let spirv = shader::compile("composite.comp", source, &extra, &[]).unwrap();
    assert_eq!(spirv, shader::precompiled("composite.comp").unwrap());
}

#[test]
fn run_time_compile_errors_name_the_file_and_line() {
    let source = "#version 460\nlayout(local_size_x = 1) in;\nvoid main() {\n  float x = undefined_thing;\n}\n";
    let err = shader::compile("broken.comp", source, &[], &[]).unwrap_err();
    assert!(err.contains("broken.comp:4"), "{err}");
    assert!(err.contains("undefined_thing"), "{err}");
    // Includes resolve against the shipped sources and generated ones.
    let extra = vec![(
        "gen/x.glsl".to_string(),
        "float f() { return 1.0; }\n".to_string(),
    )];
    let ok = "#version 460\nlayout(local_size_x = 1) in;\n#include <gen/x.glsl>\n#include <inc/sdf.glsl>\nvoid main() { float y = f() + sdBox(vec3(0), vec3(1)); }\n";
    shader::compile("ok.comp", ok, &extra, &[]).unwrap();
    let missing = "#version 460\n#include <inc/nope.glsl>\nvoid main() {}\n";
    let err = shader::compile("m.comp", missing, &[], &[]).unwrap_err();
    assert!(err.contains("inc/nope.glsl"), "{err}");
}

#[test]
fn gpu_time_is_measured_and_workgroups_do_not_change_the_image() {
    let device = common::device();
    assert!(
        device.adapter.timestamps,
        "{} has no timestamps",
        device.adapter.name
    );
    let scene = Scene::seed();
    let mut images = Vec::new();
    for workgroup in [[8, 8], [16, 8], [32, 4], [1, 1]] {
        // 97x61: not a multiple of any workgroup.
        let compiled = CompiledScene::new(&scene).unwrap();
        let mut renderer = Renderer::new(&device, &compiled, [97, 61], workgroup).unwrap();
        let frame = renderer.frame(&Params::from_scene(&scene, 1.0)).unwrap();
        let ms = frame.gpu_ms.unwrap();
        assert!(ms > 0.0 && ms < 10_000.0, "GPU time {ms} ms");
        images.push(frame.rgba);
    }
    assert!(
        images.windows(2).all(|w| w[0] == w[1]),
        "the workgroup changed the picture"
    );
    // Every pixel was written: the edge column and row are not left empty.
    assert!(images[0].chunks(4).all(|p| p[3] == 255));
    common::assert_no_validation_errors(&device);
}

#[test]
fn devices_open_and_close_without_leaks() {
    // Opening and dropping devices repeatedly releases everything (the
    // validation layer reports leaked objects at vkDestroyDevice).
    common::logger();
    for _ in 0..3 {
        let device = Device::open(None).unwrap();
        common::require_validation(&device);
        let counts = device.instance.validation_counts();
        let mut r = Renderer::new(
            &device,
            &CompiledScene::new(&Scene::seed()).unwrap(),
            [8, 8],
            DEFAULT_WORKGROUP,
        )
        .unwrap();
        r.frame(&Params::from_scene(&Scene::seed(), 0.0)).unwrap();
        drop(r);
        drop(device);
        assert_eq!(
            counts.errors(),
            0,
            "errors while releasing (leaked objects?)"
        );
    }
}

/// Guards the leak check above: an object left alive when the device goes
/// is reported, and counted after the instance is gone.
#[test]
fn a_leaked_object_is_reported() {
    let device = Device::open(None).unwrap();
    // Without the layer nothing could report it: fail, not pass.
    common::require_validation(&device);
    let counts = device.instance.validation_counts();
    // SAFETY: a valid fence, deliberately never destroyed.
    let _fence = unsafe {
        device
            .raw
            .create_fence(&vk::FenceCreateInfo::default(), None)
    }
    .unwrap();
    drop(device);
    assert!(counts.errors() > 0, "the leaked fence was not reported");
}
