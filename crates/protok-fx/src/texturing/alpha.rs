//! (being written)
use super::TechniqueFrame;
use crate::Result;
use protok::Device;

/// (being written)
pub fn decals_demo(_device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let (image, _) = super::frame_targets(width, height, protok::glam::Vec3::ZERO)?;
    Ok(TechniqueFrame {
        image,
        passes: Vec::new(),
        pictures: Vec::new(),
    })
}

/// (being written)
pub fn cutout_demo(_device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let (image, _) = super::frame_targets(width, height, protok::glam::Vec3::ZERO)?;
    Ok(TechniqueFrame {
        image,
        passes: Vec::new(),
        pictures: Vec::new(),
    })
}
