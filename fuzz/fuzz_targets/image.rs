//! Image files through protok's loader (PNG, JPEG, HDR by content; EXR by file), then a
//! mip chain and a few samples of what decodes.
#![no_main]
use libfuzzer_sys::fuzz_target;
use protok::glam::Vec2;
use protok::{ColorSpace, Sampler, Texture};
#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let decoded = if data.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        let path = common::scratch("f.exr", data);
        Texture::load_with_limits(&path, ColorSpace::Linear, &common::LIMITS)
    } else {
        Texture::decode_with_limits(data, ColorSpace::Srgb, &common::LIMITS)
    };
    if let Ok(mut t) = decoded {
        t.generate_mipmaps();
        for uv in [Vec2::ZERO, Vec2::splat(0.5), Vec2::new(1.7, -0.3)] {
            let _ = Sampler::TRILINEAR.sample_level(&t, uv, 0.5);
            let _ =
                Sampler::TRILINEAR.sample_grad(&t, uv, Vec2::new(0.3, 0.0), Vec2::new(0.0, 0.01));
        }
    }
});
