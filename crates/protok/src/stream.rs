//! Stream output: the last pre-raster stage's vertices written straight to memory.
//!
//! Stage: after the vertex stage (or the geometry stage, when the draw has one), before
//! clipping. Every primitive leaving that stage is written, whole and in order, into one or
//! more [`StreamBuffer`]s: each buffer takes a *selection* of the vertex's outputs (a function
//! from the [`VertexOutput`] to the buffer's record type, e.g. only position and velocity).
//! Strips are written as lists (a triangle strip of 4 vertices becomes 6 records).
//!
//! When the next primitive does not fit in every buffer, writing stops for all of them (no
//! partial primitive, nothing past the capacity) and the overflow is reported: the draw's
//! [`StreamStats`] count the primitives written and the primitives that would have been
//! written with room enough (`primitives_needed`), as Vulkan's transform feedback query does.
//!
//! A captured buffer is a vertex buffer: [`StreamBuffer::draw`] draws exactly the vertices
//! written so far (draw-auto), so N passes that read one buffer and write another are the
//! GPGPU loop. With [`Pipeline::rasterizer_discard`](crate::Pipeline::rasterizer_discard)
//! (or [`Device::stream_out`](crate::Device::stream_out), which needs no targets) nothing is
//! rasterized.
//!
//! ```
//! use protok::*;
//! use protok::glam::{Vec3, Vec4};
//!
//! /// Moves every particle by its velocity.
//! struct Advance;
//! impl VertexShader for Advance {
//!     type Vertex = [Vec3; 2];
//!     type Varyings = Vec3;
//!     fn shade(&self, p: &[Vec3; 2], _: VertexIds) -> VertexOutput<Vec3> {
//!         VertexOutput::new((p[0] + p[1]).extend(1.0), p[1])
//!     }
//! }
//! let device = Device::new(1)?;
//! let start = vec![[Vec3::ZERO, Vec3::X]; 3];
//! let mut next = StreamBuffer::new(3)?;
//! let pipeline = Pipeline { topology: Topology::PointList, ..Pipeline::default() };
//! let mut so = StreamOutput::new().buffer(&mut next, |v: &VertexOutput<Vec3>| {
//!     [v.position.truncate(), v.varyings]
//! });
//! let stats = device.stream_out(&pipeline, &Advance, &Draw::new(&start), &mut so)?;
//! drop(so);
//! assert_eq!(stats.stream.primitives_written, 3);
//! assert_eq!(next.vertices()[0], [Vec3::X, Vec3::X]);
//! assert_eq!(next.draw().vertices.len(), 3); // draw-auto: the count comes from the capture
//! # Ok::<(), protok::Error>(())
//! ```
use crate::error::{Error, Result};
use crate::input::Draw;
use crate::shader::VertexOutput;

/// The most records one stream buffer may hold (a guard against absurd allocations).
pub const MAX_STREAM_RECORDS: usize = 1 << 28;

/// Primitive counters of the stream output of one draw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StreamStats {
    /// Primitives written to every buffer.
    pub primitives_written: u64,
    /// Primitives that reached stream output (written or not): more than `written` means
    /// the buffers overflowed.
    pub primitives_needed: u64,
}

impl StreamStats {
    /// Whether some primitive did not fit.
    pub fn overflowed(&self) -> bool {
        self.primitives_needed > self.primitives_written
    }
    /// Adds another draw's counters.
    pub fn add(&mut self, o: &StreamStats) {
        self.primitives_written += o.primitives_written;
        self.primitives_needed += o.primitives_needed;
    }
}

/// A buffer of records that stream output appends to, with a fixed capacity.
///
/// ```
/// use protok::StreamBuffer;
/// let mut b = StreamBuffer::<[f32; 4]>::new(6).unwrap();
/// assert_eq!((b.len(), b.capacity()), (0, 6));
/// b.clear();
/// assert!(StreamBuffer::<u8>::new(usize::MAX).is_err());
/// ```
#[derive(Clone, Debug)]
pub struct StreamBuffer<T> {
    data: Vec<T>,
    capacity: usize,
}

impl<T: Copy> StreamBuffer<T> {
    /// An empty buffer for `capacity` records (vertices). Errors past
    /// [`MAX_STREAM_RECORDS`].
    pub fn new(capacity: usize) -> Result<Self> {
        if capacity > MAX_STREAM_RECORDS {
            return Err(Error::LimitExceeded {
                what: "stream buffer capacity (records)".into(),
                cap: "MAX_STREAM_RECORDS",
                value: capacity as u64,
                limit: MAX_STREAM_RECORDS as u64,
            });
        }
        let mut data = Vec::new();
        data.try_reserve_exact(capacity)
            .map_err(|_| Error::LimitExceeded {
                what: "stream buffer allocation (bytes)".into(),
                cap: "the allocator's maximum",
                value: (capacity * std::mem::size_of::<T>()) as u64,
                limit: isize::MAX as u64,
            })?;
        Ok(StreamBuffer { data, capacity })
    }
    /// A buffer already holding `records` (e.g. initial particle state), with room for
    /// `capacity` in all.
    pub fn with_contents(records: &[T], capacity: usize) -> Result<Self> {
        let mut b = StreamBuffer::new(capacity.max(records.len()))?;
        b.data.extend_from_slice(records);
        Ok(b)
    }
    /// The records written so far.
    pub fn vertices(&self) -> &[T] {
        &self.data
    }
    /// Number of records written.
    pub fn len(&self) -> usize {
        self.data.len()
    }
    /// Whether nothing was written.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    /// Records the buffer can hold.
    pub fn capacity(&self) -> usize {
        self.capacity
    }
    /// Room left, in records.
    pub fn room(&self) -> usize {
        self.capacity - self.data.len()
    }
    /// Rewinds the buffer: the next capture writes from the start (binding at offset 0).
    pub fn clear(&mut self) {
        self.data.clear();
    }
    /// A draw of the records written so far (draw-auto: the vertex count comes from the
    /// capture, never from the application).
    pub fn draw(&self) -> Draw<'_, T> {
        Draw::new(&self.data)
    }
}

/// One bound buffer and its selection of outputs.
trait Sink<V>: Send {
    fn room(&self) -> usize;
    /// Appends the selection of every vertex of `verts` (one dynamic call per batch; the
    /// loop inside is monomorphised for the buffer's selection).
    fn write(&mut self, verts: &[VertexOutput<V>]);
}

struct Bound<'a, T, F> {
    buffer: &'a mut StreamBuffer<T>,
    select: F,
}

impl<V, T: Copy + Send, F: Fn(&VertexOutput<V>) -> T + Send> Sink<V> for Bound<'_, T, F> {
    fn room(&self) -> usize {
        self.buffer.room()
    }
    fn write(&mut self, verts: &[VertexOutput<V>]) {
        self.buffer.data.extend(verts.iter().map(&self.select));
    }
}

/// The stream output bindings of a draw: buffers and what each captures. Writes append to
/// what a buffer already holds ([`StreamBuffer::clear`] rewinds it).
pub struct StreamOutput<'a, V> {
    sinks: Vec<Box<dyn Sink<V> + 'a>>,
}

impl<V> Default for StreamOutput<'_, V> {
    fn default() -> Self {
        StreamOutput { sinks: Vec::new() }
    }
}

impl<'a, V: 'a> StreamOutput<'a, V> {
    /// No buffers bound (primitives are still counted as needed).
    pub fn new() -> Self {
        StreamOutput::default()
    }
    /// Binds the next buffer: `select` picks, from each vertex, the record written.
    pub fn buffer<T, F>(mut self, buffer: &'a mut StreamBuffer<T>, select: F) -> Self
    where
        T: Copy + Send + 'a,
        F: Fn(&VertexOutput<V>) -> T + Send + 'a,
    {
        self.sinks.push(Box::new(Bound { buffer, select }));
        self
    }
    /// Number of bound buffers.
    pub fn buffers(&self) -> usize {
        self.sinks.len()
    }

    /// Writes the primitives of `verts` (`per_prim` vertices each, in order), stopping for
    /// good at the first that does not fit every buffer; `stopped` carries that state
    /// across the batches of one draw.
    pub(crate) fn write_primitives(
        &mut self,
        verts: &[VertexOutput<V>],
        per_prim: usize,
        stopped: &mut bool,
        stats: &mut StreamStats,
    ) {
        let n = verts.len() / per_prim;
        stats.primitives_needed += n as u64;
        if *stopped {
            return;
        }
        let fit = self
            .sinks
            .iter()
            .map(|s| s.room() / per_prim)
            .min()
            .unwrap_or(n)
            .min(n);
        if fit < n {
            *stopped = true;
        }
        stats.primitives_written += fit as u64;
        for s in self.sinks.iter_mut() {
            s.write(&verts[..fit * per_prim]);
        }
    }
}
