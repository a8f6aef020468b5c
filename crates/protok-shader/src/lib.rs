//! Run-time shader programs for protok: WGSL and GLSL source, parsed and validated by naga,
//! lowered to a register program and executed on the CPU.
//!
//! Stage: this crate hosts the programmable stages (vertex and fragment) for programs that
//! are not Rust types. [`ShaderModule`] holds one validated naga module; [`Program`] is one of
//! its entry points lowered for execution (every function call inlined, every value in a
//! register of four lanes); [`ProgramVs`] and [`ProgramFs`] are protok's
//! [`VertexShader`](protok::VertexShader) and [`FragmentShader`](protok::FragmentShader) around
//! a program and its [`Bindings`].
//!
//! Execution follows a GPU's: a fragment program runs on a whole 2x2 quad at once, helper
//! lanes included, so `dpdx`/`dpdy` and implicit-LOD sampling see the neighbouring lanes;
//! divergent control flow (if/else, loops, switch, early return, discard) runs under lane
//! masks. `discard` demotes the lane to a helper, as WGSL specifies: it keeps executing for
//! its neighbours' derivatives and writes nothing.
//!
//! Binding model:
//! - uniforms: every field of a `var<uniform>` (struct members by name, nested ones as
//!   `outer.inner`; a non-struct uniform by the variable's name) is a [`UniformField`] the
//!   caller sets by name;
//! - textures and samplers by the variable's name ([`TextureBinding`], [`SamplerBinding`]),
//!   with protok's sampler state (comparison samplers and cube maps included);
//! - vertex inputs by `@location`: location `k` is the `k`-th field of the vertex layout the
//!   caller describes; varyings by `@location`: location `k` is the `k`-th field of the
//!   varyings struct ([`protok::Varyings::LAYOUT`]); fragment outputs by `@location` are the
//!   colour targets (MRT), `@builtin(frag_depth)` writes depth;
//! - builtins: `position`, `front_facing`, `vertex_index`, `instance_index`.
//!
//! ```
//! use protok_shader::{Language, ShaderModule, Stage};
//! let src = "
//!     struct U { tint: vec4<f32> };
//!     @group(0) @binding(0) var<uniform> u: U;
//!     @fragment fn main(@location(0) c: vec4<f32>) -> @location(0) vec4<f32> {
//!         return c * u.tint;
//!     }";
//! let module = ShaderModule::parse("tint.wgsl", src, Language::Wgsl).unwrap();
//! let program = module.program("main").unwrap();
//! assert_eq!(program.stage(), Stage::Fragment);
//! assert_eq!(program.uniforms()[0].name, "tint");
//! ```
mod exec;
mod front;
mod jit;
mod lower;
mod stage;

pub use front::{default_engine, with_engine, Language, ShaderModule, Stage};
pub use lower::{
    Builtin, Engine, FieldType, Program, SamplerBinding, TextureBinding, TextureDim, UniformField,
};
pub use stage::{Bindings, ProgramFs, ProgramVs, TextureRef};

/// What can go wrong with a shader.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum Error {
    /// The source did not parse or validate. `offset` is the byte offset in the source the
    /// message is about (line and column are computed from it).
    #[error("{origin}:{line}:{column}: {message}")]
    Source {
        /// The file (or label) of the source.
        origin: String,
        /// 1-based line.
        line: u32,
        /// 1-based column (bytes).
        column: u32,
        /// 0-based byte offset in the source.
        offset: usize,
        /// naga's message.
        message: String,
    },
    /// The program uses something protok does not run (named), or binds it wrongly.
    #[error("{origin}: entry point `{entry}`: {message}")]
    Unsupported {
        /// The file (or label) of the source.
        origin: String,
        /// The entry point.
        entry: String,
        /// What is not supported.
        message: String,
    },
    /// A binding set at draw time does not fit the program.
    #[error("binding `{name}`: {message}")]
    Binding {
        /// The uniform, texture or sampler.
        name: String,
        /// What is wrong.
        message: String,
    },
}

/// The result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;
