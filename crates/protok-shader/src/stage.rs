//! protok's stage traits around a program: [`ProgramVs`] and [`ProgramFs`], and the
//! [`Bindings`] (uniform values, textures, samplers) of one draw.
// Lane loops index several per-lane arrays at once; `for l in 0..4` reads best.
#![allow(clippy::needless_range_loop)]
use crate::exec::{self, Ctx, Lane};
use crate::lower::{Builtin, FieldType, Io, Program};
use crate::{Error, Result, Stage};
use glam::{Vec2, Vec3, Vec4};
use protok::{
    ColorTarget, DepthStencilTarget, Fragment, FragmentOutput, FragmentShader, Quad, Sampler,
    TexelSource, Texture, Varyings, VertexIds, VertexOutput, VertexShader,
};
use std::cell::RefCell;
use std::marker::PhantomData;
use std::sync::Arc;

/// A texture (or a render target read as one) bound to a program.
#[derive(Clone, Copy, Debug)]
pub enum TextureRef<'a> {
    /// A texture.
    Texture(&'a Texture),
    /// A colour target.
    Color(&'a ColorTarget),
    /// A depth(-stencil) target: depth in the first component.
    Depth(&'a DepthStencilTarget),
}

macro_rules! with_tex {
    ($t:expr, $x:ident => $body:expr) => {
        match $t {
            TextureRef::Texture($x) => $body,
            TextureRef::Color($x) => $body,
            TextureRef::Depth($x) => $body,
        }
    };
}

impl TextureRef<'_> {
    pub(crate) fn levels(&self) -> u32 {
        with_tex!(*self, t => t.levels())
    }
    pub(crate) fn size(&self, level: u32) -> (u32, u32, u32) {
        with_tex!(*self, t => {
            let level = level.min(t.levels() - 1);
            let (w, h) = t.level_size(level);
            (w, h, t.layers(level))
        })
    }
    /// Implicit-LOD samples for the four lanes of a quad of coordinates.
    pub(crate) fn texture_quad(&self, q: &Quad<Vec2>, s: &Sampler) -> [Vec4; 4] {
        with_tex!(*self, t => Fragment::new(q, 0).texture_quad(s, t, |v| *v))
    }
    pub(crate) fn texture_array(&self, f: &Fragment<Vec2>, s: &Sampler, layer: f32) -> Vec4 {
        with_tex!(*self, t => f.texture_array(s, t, |v| *v, layer))
    }
    pub(crate) fn sample_grad2(
        &self,
        s: &Sampler,
        uv: Vec2,
        dx: Vec2,
        dy: Vec2,
        layer: Option<f32>,
    ) -> Vec4 {
        with_tex!(*self, t => match layer {
            None => s.sample_grad(t, uv, dx, dy),
            Some(l) => s.sample_array_grad(t, uv, l, dx, dy),
        })
    }
    pub(crate) fn sample_grad3(
        &self,
        s: &Sampler,
        cube: bool,
        p: Vec3,
        dx: Vec3,
        dy: Vec3,
    ) -> Vec4 {
        with_tex!(*self, t => if cube {
            s.sample_cube_grad(t, p, dx, dy)
        } else {
            s.sample_3d_grad(t, p, dx, dy)
        })
    }
    pub(crate) fn sample_compare(&self, s: &Sampler, uv: Vec2, z: f32) -> f32 {
        with_tex!(*self, t => s.sample_compare(t, uv, z))
    }
    /// `textureLoad`: out-of-range coordinates, layers or levels read zero (robust access).
    pub(crate) fn load(&self, level: i32, x: i32, y: i32, layer: i32) -> Vec4 {
        with_tex!(*self, t => {
            if level < 0 || level as u32 >= t.levels() || x < 0 || y < 0 || layer < 0 {
                return Vec4::ZERO;
            }
            let (w, h) = t.level_size(level as u32);
            if x as u32 >= w || y as u32 >= h || layer as u32 >= t.layers(level as u32) {
                return Vec4::ZERO;
            }
            t.fetch_layer(level as u32, x as u32, y as u32, layer as u32)
        })
    }
}

/// What one draw binds to a program: uniform values, textures and samplers.
///
/// ```
/// use protok_shader::{Bindings, Language, ShaderModule};
/// let m = ShaderModule::parse("t.wgsl", "
///     struct U { gain: f32, tint: vec3<f32> };
///     @group(0) @binding(0) var<uniform> u: U;
///     @fragment fn main() -> @location(0) vec4<f32> { return vec4<f32>(u.tint * u.gain, 1.0); }",
///     protok_shader::Language::Wgsl).unwrap();
/// let p = m.program("main").unwrap();
/// let mut b = Bindings::new(&p);
/// b.set_floats("gain", &[2.0]).unwrap();
/// assert!(b.set_floats("tint", &[1.0]).is_err()); // three components expected
/// assert!(b.set_floats("nope", &[1.0]).is_err());
/// ```
#[derive(Clone, Debug)]
pub struct Bindings<'a> {
    program: Arc<Program>,
    regs: Vec<Lane>,
    textures: Vec<Option<TextureRef<'a>>>,
    samplers: Vec<Sampler>,
}

impl<'a> Bindings<'a> {
    /// Zero uniforms, no textures, default (trilinear) samplers.
    pub fn new(program: &Arc<Program>) -> Bindings<'a> {
        Bindings {
            program: program.clone(),
            regs: program.template.clone(),
            textures: vec![None; program.textures.len()],
            samplers: vec![Sampler::TRILINEAR; program.samplers.len()],
        }
    }

    /// The program.
    pub fn program(&self) -> &Arc<Program> {
        &self.program
    }

    fn field(&self, name: &str, n: usize) -> Result<(u32, FieldType)> {
        let f = self
            .program
            .uniforms
            .iter()
            .find(|u| u.name == name)
            .ok_or_else(|| Error::Binding {
                name: name.to_string(),
                message: format!(
                    "the program has no such uniform; it has: {}",
                    self.program
                        .uniforms
                        .iter()
                        .map(|u| u.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })?;
        if f.ty.components() != n {
            return Err(Error::Binding {
                name: name.to_string(),
                message: format!(
                    "is a {} ({} components); {n} given",
                    f.ty.wgsl(),
                    f.ty.components()
                ),
            });
        }
        Ok((f.slot, f.ty))
    }

    /// Writes `v` into field `name`, each value converted to the field's bits by `bits`.
    fn set_values<T: Copy>(
        &mut self,
        name: &str,
        v: &[T],
        bits: impl Fn(T, FieldType) -> u32,
    ) -> Result<()> {
        let (slot, ty) = self.field(name, v.len())?;
        for (i, x) in v.iter().enumerate() {
            self.regs[slot as usize + i] = [bits(*x, ty); 4];
        }
        Ok(())
    }

    /// Sets a float (vector, matrix column-major) uniform; an integer or bool field takes
    /// the values converted.
    pub fn set_floats(&mut self, name: &str, v: &[f32]) -> Result<()> {
        self.set_values(name, v, |x, ty| match ty {
            FieldType::Int(_) => x as i32 as u32,
            FieldType::Uint(_) => x as u32,
            FieldType::Bool(_) => (x != 0.0) as u32,
            _ => x.to_bits(),
        })
    }

    /// Sets an integer uniform (a float field takes the values converted).
    pub fn set_ints(&mut self, name: &str, v: &[i32]) -> Result<()> {
        self.set_values(name, v, |x, ty| match ty {
            FieldType::Float(_) | FieldType::Matrix { .. } => (x as f32).to_bits(),
            FieldType::Bool(_) => (x != 0) as u32,
            _ => x as u32,
        })
    }

    /// Sets a bool uniform (numeric fields take 0 or 1).
    pub fn set_bools(&mut self, name: &str, v: &[bool]) -> Result<()> {
        self.set_values(name, v, |x, ty| match ty {
            FieldType::Float(_) | FieldType::Matrix { .. } => (x as u32 as f32).to_bits(),
            _ => x as u32,
        })
    }

    /// Binds a texture by the variable's name.
    pub fn bind_texture(&mut self, name: &str, t: TextureRef<'a>) -> Result<()> {
        let i = self
            .program
            .textures
            .iter()
            .position(|b| b.name == name)
            .ok_or_else(|| Error::Binding {
                name: name.to_string(),
                message: "the program has no such texture".into(),
            })?;
        self.textures[i] = Some(t);
        Ok(())
    }

    /// Sets a sampler by the variable's name.
    pub fn bind_sampler(&mut self, name: &str, s: Sampler) -> Result<()> {
        let i = self
            .program
            .samplers
            .iter()
            .position(|b| b.name == name)
            .ok_or_else(|| Error::Binding {
                name: name.to_string(),
                message: "the program has no such sampler".into(),
            })?;
        self.samplers[i] = s;
        Ok(())
    }

    /// The textures, every one bound, or the name of the first that is not.
    fn bound_textures(&self) -> Result<Vec<TextureRef<'a>>> {
        self.textures
            .iter()
            .zip(&self.program.textures)
            .map(|(t, b)| {
                t.ok_or_else(|| Error::Binding {
                    name: b.name.clone(),
                    message: "texture not bound".into(),
                })
            })
            .collect()
    }
}

thread_local! {
    /// The registers of the stage that ran last on this thread (by its id).
    static SCRATCH: RefCell<(u64, Vec<Lane>)> = const { RefCell::new((0, Vec::new())) };
}

/// A fresh id for a stage object (its registers' owner in [`SCRATCH`]).
fn stage_id() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// Runs `program` on registers initialised from `template`; `setup` writes the inputs,
/// `finish` reads the outputs. Returns what `finish` returns.
#[allow(clippy::too_many_arguments)] // one call per stage; a struct would only rename them
fn invoke<R>(
    id: u64,
    program: &Program,
    template: &[Lane],
    textures: &[TextureRef],
    samplers: &[Sampler],
    lower_left: bool,
    mask: u8,
    setup: impl FnOnce(&mut [Lane]),
    finish: impl FnOnce(&[Lane], u8) -> R,
) -> R {
    SCRATCH.with(|s| {
        let mut scratch = s.borrow_mut();
        let (owner, regs) = &mut *scratch;
        // The template (constants, uniforms, zeros) is copied when another stage ran here
        // last. Within one stage's invocations it stays: those registers are never written,
        // and every other register an invocation reads it writes first (inputs, locals and
        // return values are initialised at each invocation), so no earlier invocation's
        // values leak into a frame.
        if *owner != id || regs.len() != template.len() {
            regs.clear();
            regs.extend_from_slice(template);
            *owner = id;
        }
        setup(regs);
        let killed = match &program.jit {
            Some(code) => code.run(regs, textures, samplers, lower_left, mask),
            None => {
                let mut cx = Ctx {
                    regs,
                    textures,
                    samplers,
                    lower_left,
                    killed: 0,
                };
                exec::run(&program.ops, &mut cx, mask);
                cx.killed
            }
        };
        finish(regs, killed)
    })
}

/// Where each program location sits in a `Varyings` struct's lanes: (slot, n, lane offset).
fn location_map<V: Varyings>(
    program: &Program,
    io: &[crate::lower::IoMap],
    what: &str,
) -> Result<Vec<(u32, u32, usize)>> {
    let mut offsets = Vec::new();
    let mut at = 0;
    for (_, n) in V::LAYOUT {
        offsets.push((at, *n));
        at += n;
    }
    let mut out = Vec::new();
    for m in io {
        if let Io::Location(l) = m.io {
            let Some(&(off, n)) = offsets.get(l as usize) else {
                return Err(Error::Unsupported {
                    origin: program.origin.clone(),
                    entry: program.entry.clone(),
                    message: format!(
                        "@location({l}): the {what} has {} locations (0..{})",
                        offsets.len(),
                        offsets.len()
                    ),
                });
            };
            if m.n as usize > n {
                return Err(Error::Unsupported {
                    origin: program.origin.clone(),
                    entry: program.entry.clone(),
                    message: format!(
                        "@location({l}) has {} components; the {what}'s field there has {n}",
                        m.n
                    ),
                });
            }
            out.push((m.slot, m.n, off));
        }
    }
    Ok(out)
}

const MAX_LANES: usize = 64;

fn check_lanes<V: Varyings>(program: &Program) -> Result<()> {
    if V::LANES > MAX_LANES {
        return Err(Error::Unsupported {
            origin: program.origin.clone(),
            entry: program.entry.clone(),
            message: format!("varyings of {} lanes (at most {MAX_LANES})", V::LANES),
        });
    }
    Ok(())
}

fn wrong_stage(program: &Program, want: Stage) -> Error {
    Error::Unsupported {
        origin: program.origin.clone(),
        entry: program.entry.clone(),
        message: format!(
            "is a {} program, used as a {} program",
            program.stage.name(),
            want.name()
        ),
    }
}

/// A vertex program: reads vertices of type `Vtx` (location `k` = the `k`-th field of
/// `Vtx`'s [`Varyings`] layout) and writes varyings `V` (location `k` = its `k`-th field).
pub struct ProgramVs<'a, Vtx, V> {
    id: u64,
    bindings: Bindings<'a>,
    textures: Vec<TextureRef<'a>>,
    inputs: Vec<(u32, u32, usize)>,
    outputs: Vec<(u32, u32, usize)>,
    builtins_in: Vec<(u32, Builtin)>,
    position: u32,
    _types: PhantomData<fn(Vtx) -> V>,
}

impl<'a, Vtx: Varyings, V: Varyings> ProgramVs<'a, Vtx, V> {
    /// The vertex stage of `bindings`' program; checks the locations against the types.
    pub fn new(bindings: Bindings<'a>) -> Result<Self> {
        let p = bindings.program.clone();
        let p = &*p;
        if p.stage != Stage::Vertex {
            return Err(wrong_stage(p, Stage::Vertex));
        }
        check_lanes::<Vtx>(p)?;
        check_lanes::<V>(p)?;
        let builtins_in = p
            .inputs
            .iter()
            .filter_map(|m| match m.io {
                Io::Builtin(b) => Some((m.slot, b)),
                _ => None,
            })
            .collect();
        let position = p
            .outputs
            .iter()
            .find(|m| m.io == Io::Builtin(Builtin::Position))
            .map(|m| m.slot)
            .unwrap_or(0);
        Ok(ProgramVs {
            id: stage_id(),
            textures: bindings.bound_textures()?,
            inputs: location_map::<Vtx>(p, &p.inputs, "vertex")?,
            outputs: location_map::<V>(p, &p.outputs, "varyings struct")?,
            builtins_in,
            position,
            bindings,
            _types: PhantomData,
        })
    }
}

impl<Vtx: Varyings, V: Varyings> VertexShader for ProgramVs<'_, Vtx, V> {
    type Vertex = Vtx;
    type Varyings = V;
    fn shade(&self, v: &Vtx, ids: VertexIds) -> VertexOutput<V> {
        let b = &self.bindings;
        invoke(
            self.id,
            &b.program,
            &b.regs,
            &self.textures,
            &b.samplers,
            false,
            1,
            |regs| {
                let mut lanes = [0f32; MAX_LANES];
                v.write_lanes(&mut lanes[..Vtx::LANES]);
                for &(slot, n, off) in &self.inputs {
                    for c in 0..n as usize {
                        regs[slot as usize + c][0] = lanes[off + c].to_bits();
                    }
                }
                for &(slot, bi) in &self.builtins_in {
                    regs[slot as usize][0] = match bi {
                        Builtin::VertexIndex => ids.vertex,
                        Builtin::InstanceIndex => ids.instance,
                        _ => 0,
                    };
                }
            },
            |regs, _| {
                let mut lanes = [0f32; MAX_LANES];
                for &(slot, n, off) in &self.outputs {
                    for c in 0..n as usize {
                        lanes[off + c] = f32::from_bits(regs[slot as usize + c][0]);
                    }
                }
                let p = self.position as usize;
                let pos = Vec4::from_array(std::array::from_fn(|c| f32::from_bits(regs[p + c][0])));
                VertexOutput::new(pos, V::read_lanes(&lanes[..V::LANES]))
            },
        )
    }
}

/// What a fragment program writes: `N` colours and, when it writes it, the depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProgramOutput<const N: usize> {
    /// The colour outputs by location.
    pub colors: [Vec4; N],
    /// `frag_depth`.
    pub depth: Option<f32>,
}

impl<const N: usize> FragmentOutput for ProgramOutput<N> {
    const TARGETS: usize = N;
    #[inline(always)]
    fn color(&self, i: usize) -> Vec4 {
        self.colors[i]
    }
    #[inline(always)]
    fn depth(&self) -> Option<f32> {
        self.depth
    }
}

/// A fragment program on varyings `V` (location `k` = the `k`-th field), writing `N` colour
/// targets; `DEPTH` when the program writes `frag_depth` (it turns early depth tests off).
pub struct ProgramFs<'a, V, const N: usize = 1, const DEPTH: bool = false> {
    id: u64,
    bindings: Bindings<'a>,
    textures: Vec<TextureRef<'a>>,
    /// (register, lane of the varyings) of every input component.
    flat_inputs: Vec<(usize, usize)>,
    builtins_in: Vec<(u32, Builtin)>,
    colors: Vec<(u32, u32, usize)>,
    depth: Option<u32>,
    _v: PhantomData<fn() -> V>,
}

impl<'a, V: Varyings, const N: usize, const DEPTH: bool> ProgramFs<'a, V, N, DEPTH> {
    /// The fragment stage of `bindings`' program; checks locations, targets and depth.
    pub fn new(bindings: Bindings<'a>) -> Result<Self> {
        let p = bindings.program.clone();
        let p = &*p;
        if p.stage != Stage::Fragment {
            return Err(wrong_stage(p, Stage::Fragment));
        }
        check_lanes::<V>(p)?;
        if p.writes_depth() != DEPTH {
            return Err(Error::Unsupported {
                origin: p.origin.clone(),
                entry: p.entry.clone(),
                message: format!(
                    "writes depth: {}, run as a program that writes depth: {DEPTH}",
                    p.writes_depth()
                ),
            });
        }
        let mut colors = Vec::new();
        for m in &p.outputs {
            if let Io::Location(l) = m.io {
                if l as usize >= N {
                    return Err(Error::Unsupported {
                        origin: p.origin.clone(),
                        entry: p.entry.clone(),
                        message: format!("writes @location({l}); {N} colour targets are bound"),
                    });
                }
                colors.push((m.slot, m.n, l as usize));
            }
        }
        let depth = p
            .outputs
            .iter()
            .find(|m| m.io == Io::Builtin(Builtin::FragDepth))
            .map(|m| m.slot);
        let flat_inputs = location_map::<V>(p, &p.inputs, "varyings struct")?
            .into_iter()
            .flat_map(|(slot, n, off)| (0..n as usize).map(move |c| (slot as usize + c, off + c)))
            .collect();
        Ok(ProgramFs {
            id: stage_id(),
            textures: bindings.bound_textures()?,
            flat_inputs,
            builtins_in: p
                .inputs
                .iter()
                .filter_map(|m| match m.io {
                    Io::Builtin(b) => Some((m.slot, b)),
                    _ => None,
                })
                .collect(),
            colors,
            depth,
            bindings,
            _v: PhantomData,
        })
    }
}

/// Writes a quad's varyings into the input registers, one register (four lanes) per
/// component: `inputs` holds (register, lane of the varyings); `M >= V::LANES`.
#[inline(always)]
fn gather_inputs<V: Varyings, const M: usize>(
    quad: &Quad<V>,
    inputs: &[(usize, usize)],
    regs: &mut [Lane],
) {
    let mut lanes = [[0f32; M]; 4];
    for l in 0..4 {
        quad.varyings[l].write_lanes(&mut lanes[l][..V::LANES]);
    }
    for &(slot, off) in inputs {
        regs[slot] = std::array::from_fn(|l| lanes[l][off].to_bits());
    }
}

impl<V: Varyings, const N: usize, const DEPTH: bool> FragmentShader for ProgramFs<'_, V, N, DEPTH> {
    type Varyings = V;
    type Output = ProgramOutput<N>;
    const WRITES_DEPTH: bool = DEPTH;

    fn shade(&self, frag: &Fragment<V>) -> Option<Self::Output> {
        // One lane alone still runs with its quad (for derivatives).
        let q = frag.quad();
        let l = frag.lane_index();
        self.shade_quad(q, 1 << l)[l]
    }

    fn shade_quad(&self, quad: &Quad<V>, live: u8) -> [Option<Self::Output>; 4] {
        let b = &self.bindings;
        invoke(
            self.id,
            &b.program,
            &b.regs,
            &self.textures,
            &b.samplers,
            quad.lower_left,
            0b1111,
            |regs| {
                // Small varyings structs need not clear the largest buffer.
                if V::LANES <= 16 {
                    gather_inputs::<V, 16>(quad, &self.flat_inputs, regs);
                } else {
                    gather_inputs::<V, MAX_LANES>(quad, &self.flat_inputs, regs);
                }
                for &(slot, bi) in &self.builtins_in {
                    for l in 0..4 {
                        match bi {
                            Builtin::Position => {
                                let p = Fragment::new(quad, l).position();
                                for c in 0..4 {
                                    regs[slot as usize + c][l] = p[c].to_bits();
                                }
                            }
                            Builtin::FrontFacing => {
                                regs[slot as usize][l] = quad.front_facing as u32;
                            }
                            _ => regs[slot as usize][l] = 0,
                        }
                    }
                }
            },
            |regs, killed| {
                let mut colors = [[Vec4::new(0.0, 0.0, 0.0, 1.0); N]; 4];
                for &(slot, n, t) in &self.colors {
                    for c in 0..n as usize {
                        let r = regs[slot as usize + c];
                        for l in 0..4 {
                            colors[l][t][c] = f32::from_bits(r[l]);
                        }
                    }
                }
                let depth = self.depth.map(|s| regs[s as usize]);
                std::array::from_fn(|l| {
                    (live & !killed & (1 << l) != 0).then(|| ProgramOutput {
                        colors: colors[l],
                        depth: depth.map(|d| f32::from_bits(d[l])),
                    })
                })
            },
        )
    }
}
