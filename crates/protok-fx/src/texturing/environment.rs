//! (being written)
use super::TechniqueFrame;
use crate::Result;
use protok::Device;

/// (being written)
pub fn sphere_map_demo(_device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let (image, _) = super::frame_targets(width, height, protok::glam::Vec3::ZERO)?;
    Ok(TechniqueFrame {
        image,
        passes: Vec::new(),
        pictures: Vec::new(),
    })
}

/// (being written)
pub fn cube_map_demo(_device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let (image, _) = super::frame_targets(width, height, protok::glam::Vec3::ZERO)?;
    Ok(TechniqueFrame {
        image,
        passes: Vec::new(),
        pictures: Vec::new(),
    })
}

/// (being written)
pub fn hdr_demo(_device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let (image, _) = super::frame_targets(width, height, protok::glam::Vec3::ZERO)?;
    Ok(TechniqueFrame {
        image,
        passes: Vec::new(),
        pictures: Vec::new(),
    })
}

/// (being written)
pub fn water_demo(_device: &Device, width: u32, height: u32) -> Result<TechniqueFrame> {
    let (image, _) = super::frame_targets(width, height, protok::glam::Vec3::ZERO)?;
    Ok(TechniqueFrame {
        image,
        passes: Vec::new(),
        pictures: Vec::new(),
    })
}
