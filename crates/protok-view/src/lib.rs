//! # protok-view: the effect development tool
//!
//! A desktop window (winit + softbuffer) showing frames protok renders on the CPU, with a
//! side panel (egui, painted by protok itself as textured, blended, scissored triangles)
//! built from the effect's parameter annotations: sliders, colour pickers, toggles,
//! choices, texture pickers, grouped as the effect file says. A technique selector, a
//! scene and preview-mesh selector, the scene's lights, the debug views of `protok
//! inspect` and the effect's own targets (G-buffers, shadow maps). The effect file is
//! watched: saving it reloads it within a second, and a broken edit shows its error
//! (file:line:col) while the last good version keeps running. Frame time (and each pass's)
//! on screen, screenshots (F12), presets of parameter values, an orbit and a fly camera,
//! and a render scale that drops automatically below 30 frames per second.
//!
//! [`Viewer`] is all of it without a window: tests and scripts drive it directly.
//!
//! ```
//! use protok_view::{Options, Viewer};
//! let mut v = Viewer::new(&Options { scene: "sphere".into(), effect: "gooch".into(), ..Options::default() }).unwrap();
//! v.apply(&protok_view::script::Command::Set("warm".into(), "1, 0.4, 0".into())).unwrap();
//! v.frame(egui::RawInput::default(), (480, 270)).unwrap();
//! let img = v.window_image().unwrap();
//! assert_eq!((img.width(), img.height()), (480, 270));
//! ```
#![warn(missing_docs)]

pub mod camera;
pub mod effect_slot;
pub mod paint;
pub mod script;
pub mod viewer;
mod widgets;
pub mod window;

pub use egui;
pub use viewer::{Options, Preset, Timings, ViewMode, Viewer};
