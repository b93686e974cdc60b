//! The products of a laid-out input ([`super::geometry`]) with the weights: per tap one
//! accumulating gemm (the `gemm` crate burn links) over the tap's view, cut into tasks for the
//! threads of rayon's pool, then one pass that drops the laid-out width's extra columns, adds
//! the bias and applies the activation.

use super::geometry::{Layout, Shape};
use super::weights::Weights;
use super::Activation;

/// Output pixels of one block of gemm calls: the block's accumulations stay in cache
/// (64 channels x 1024 pixels = 256 KiB).
const BLOCK: usize = 1024;

/// Pixels below which a block is not split further for more threads: its output channels are
/// split instead, so that no two threads pack the same weights.
const MIN_BLOCK: usize = 256;

/// `x` (`[n, cin, h, w]`, NCHW) convolved with `weight` at `shape`'s stride and zero padding,
/// plus `bias`, then `act`, in one pass. Panics if the slices do not match `shape`, the kernel
/// and stride are not [`Shape::supported`], or the weights are tap-major for a shape that
/// [stacks](Shape::stacks) (programming errors: the callers take all from tensors of that
/// shape).
pub fn convolution(
    x: &[f32],
    weight: Weights,
    bias: Option<&[f32]>,
    shape: Shape,
    act: Activation,
) -> Vec<f32> {
    let Shape {
        n,
        cin,
        cout,
        h,
        w,
        kernel,
        stride,
        pad,
    } = shape;
    assert!(
        Shape::supported(kernel, stride, pad),
        "unsupported {shape:?}"
    );
    assert!(n * cin * cout * h * w > 0, "empty {shape:?}");
    assert_eq!(x.len(), n * cin * h * w, "input does not match {shape:?}");
    let taps = kernel * kernel;
    assert_eq!(
        weight.values().len(),
        cout * cin * taps,
        "weight does not match {shape:?}"
    );
    assert!(
        !(shape.stacks() && matches!(weight, Weights::TapMajor(_))),
        "tap-major weights for the stacked {shape:?}"
    );
    if let Some(b) = bias {
        assert_eq!(b.len(), cout, "bias does not match {shape:?}");
    }
    let lay = shape.layout();
    let (oh, ow) = shape.out();
    let mut out = vec![0.0f32; n * cout * oh * ow];
    let mut run = |(laid, acc): &mut (Vec<f32>, Vec<f32>)| {
        laid.resize(lay.extent(cin, kernel, stride), 0.0);
        // Never read before the first tap writes it.
        acc.resize(cout * lay.pixels(), 0.0);
        let parts = Parts { weight, bias, act };
        convolve(
            x,
            parts,
            shape,
            (laid, &mut acc[..cout * lay.pixels()]),
            &mut out,
        );
    };
    // A thread that waits inside a rayon pool may run another task meanwhile, which may be
    // another convolution on this thread: it gets buffers of its own.
    SCRATCH.with(|scratch| match scratch.try_borrow_mut() {
        Ok(mut buffers) => run(&mut buffers),
        Err(_) => run(&mut (Vec::new(), Vec::new())),
    });
    out
}

thread_local! {
    /// The laid-out input and the accumulator, kept between calls: a model's convolutions run
    /// one after another on a thread, and fresh buffers of this size cost page faults.
    static SCRATCH: std::cell::RefCell<(Vec<f32>, Vec<f32>)> = const {
        std::cell::RefCell::new((Vec::new(), Vec::new()))
    };
}

/// What a convolution applies besides its input.
#[derive(Clone, Copy)]
struct Parts<'a> {
    weight: Weights<'a>,
    bias: Option<&'a [f32]>,
    act: Activation,
}

/// The accumulator's pointer, shared by the threads that write disjoint blocks of it.
#[derive(Clone, Copy)]
struct Accumulator(*mut f32);

// SAFETY: the tasks of `convolve` write disjoint rectangles of the accumulator, which outlives
// them.
unsafe impl Send for Accumulator {}
unsafe impl Sync for Accumulator {}

impl Accumulator {
    /// The pointer (a method, so closures capture the whole `Send` wrapper, not the field).
    fn at(self, offset: usize) -> *mut f32 {
        // SAFETY: callers stay inside the accumulator (see `convolve`).
        unsafe { self.0.add(offset) }
    }
}

/// How one image's products are cut into tasks: blocks of pixels and, where there are fewer
/// blocks than threads, groups of output channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Split {
    /// Pixels per block (the last may have fewer).
    pub block: usize,
    /// Blocks of pixels.
    pub blocks: usize,
    /// Output channels per group (the last may have fewer).
    pub group: usize,
    /// Groups of output channels.
    pub groups: usize,
}

impl Split {
    /// Blocks of at most `most` pixels (at most [`BLOCK`]), as even as the pool's threads want
    /// them (a multiple of gemm's 16-row kernel) down to [`MIN_BLOCK`]; below it, one block and
    /// the output channels split among the threads.
    pub fn new(pixels: usize, cout: usize, threads: usize, most: usize) -> Self {
        let threads = threads.max(1);
        let most = most.clamp(16, BLOCK);
        let even = pixels.div_ceil(threads).next_multiple_of(16);
        let (block, groups) = if threads == 1 || even >= MIN_BLOCK.min(most) {
            (most.min(even), 1)
        } else {
            let block = most.min(pixels.next_multiple_of(16));
            let groups = threads.div_ceil(pixels.div_ceil(block));
            (block, groups.min(cout.max(1)))
        };
        let group = cout.div_ceil(groups).max(1);
        Self {
            block,
            blocks: pixels.div_ceil(block),
            group,
            groups: cout.div_ceil(group),
        }
    }
}

/// Floats of a stacked panel: blocks shrink so that one stays in a core's L2 cache.
const PANEL: usize = 64 * 1024;

/// [`convolution`] with its scratch buffers. The tasks of [`Split`] are independent: with more
/// than one thread in the pool they run in parallel, each a serial gemm (gemm's own threading
/// splits these small products worse).
fn convolve(
    x: &[f32],
    parts: Parts,
    shape: Shape,
    (laid, acc): (&mut [f32], &mut [f32]),
    out: &mut [f32],
) {
    use rayon::prelude::*;
    let Shape {
        cin,
        cout,
        h,
        w,
        kernel,
        stride,
        ..
    } = shape;
    let lay = shape.layout();
    let pixels = lay.pixels();
    assert_eq!(acc.len(), cout * pixels);
    let threads = rayon::current_num_threads();
    let depth = cin * kernel * kernel;
    let stacked = shape.stacks();
    let most = if stacked {
        (PANEL / depth).max(16)
    } else {
        BLOCK
    };
    let split = Split::new(pixels, cout, threads, most);
    let tasks = split.blocks * split.groups;
    let (oh, ow) = shape.out();
    for (img, out_img) in x
        .chunks_exact(cin * h * w)
        .zip(out.chunks_exact_mut(cout * oh * ow))
    {
        lay.arrange(img, laid, shape, threads > 1);
        let src = &*laid;
        // Every read of every task lies inside `src`, checked once here.
        assert!(src.len() >= lay.extent(cin, kernel, stride));
        let dst = Accumulator(acc.as_mut_ptr());
        let one = |task: usize| {
            let t = Task::new(task, split, shape, lay);
            match parts.weight {
                Weights::Burn(weight) if stacked => t.stacked(src, weight, dst),
                weight => t.per_tap(src, weight, dst),
            }
        };
        if threads > 1 && tasks > 1 {
            (0..tasks).into_par_iter().for_each(one);
        } else {
            (0..tasks).for_each(one);
        }
        finish(acc, parts, (out_img, lay, ow), threads > 1);
    }
}

/// One task's rectangle of the accumulator: pixels `start..start + len` of output channels
/// `first..first + n`.
struct Task {
    start: usize,
    len: usize,
    first: usize,
    n: usize,
    shape: Shape,
    lay: Layout,
}

impl Task {
    fn new(task: usize, split: Split, shape: Shape, lay: Layout) -> Self {
        let start = (task / split.groups) * split.block;
        let first = (task % split.groups) * split.group;
        Self {
            start,
            len: split.block.min(lay.pixels() - start),
            first,
            n: split.group.min(shape.cout - first),
            shape,
            lay,
        }
    }

    /// Where tap `tap` of channel `c` reads this task's first pixel in `src`.
    fn view(&self, c: usize, tap: usize) -> usize {
        let k = self.shape.kernel;
        let at = self.lay.tap_offset(self.shape.stride, tap / k, tap % k);
        c * self.lay.channel_stride() + at + self.start
    }

    /// This task's rectangle of `dst` set to (or, with `accumulate`, increased by) the
    /// product of `lhs` (`len` pixels down, unit stride, by `depth` columns `lhs_cs` apart)
    /// and the weights at `rhs` (output channel `o` of this task, column `k`: `rhs[o * depth *
    /// step + k * step]`), on the calling thread.
    ///
    /// # Safety
    /// `lhs` must be readable for `len` floats in each of its `depth` columns, `rhs` for the
    /// `n x depth` weights at that spacing, and this task's rectangle of `dst` writable by this
    /// task alone.
    unsafe fn product(
        &self,
        (dst, accumulate): (Accumulator, bool),
        (lhs, lhs_cs): (*const f32, usize),
        (rhs, depth, step): (*const f32, usize, usize),
    ) {
        let pixels = self.lay.pixels();
        // SAFETY: the caller's contract; dst's rectangle starts at column `first`, row `start`.
        unsafe {
            gemm::gemm(
                self.len,
                self.n,
                depth,
                dst.at(self.first * pixels + self.start),
                pixels as isize,
                1,
                accumulate,
                lhs,
                lhs_cs as isize,
                1,
                rhs,
                (depth * step) as isize,
                step as isize,
                1.0,
                1.0,
                false,
                false,
                false,
                gemm::Parallelism::None,
            );
        }
    }

    /// One accumulating product per tap over the tap's view, read in place.
    fn per_tap(&self, src: &[f32], weight: Weights, dst: Accumulator) {
        let (cin, taps) = (self.shape.cin, self.shape.kernel * self.shape.kernel);
        for tap in 0..taps {
            let (at, step) = weight.tap(&self.shape, self.first, tap);
            // SAFETY: lhs reads rows start..start+len (stride 1) of columns 0..cin (stride
            // channel_stride) from `view(0, tap)`: inside the extent `convolve` asserted, since
            // start + len <= pixels. rhs reads weight[at + (o - first)*cin*step + c*step] for
            // first <= o < first+n <= cout, c < cin: in either order that is the weight of
            // (o, c, tap) (`Weights::tap`), inside `weight` (length checked by `convolution`). dst writes rows start..start+len of columns first..first+n
            // (stride pixels) of the accumulator, length cout*pixels (asserted by `convolve`):
            // tasks write disjoint rectangles. The accumulator is its own allocation; the input
            // and weights are only read.
            unsafe {
                self.product(
                    (dst, tap > 0),
                    (
                        src.as_ptr().add(self.view(0, tap)),
                        self.lay.channel_stride(),
                    ),
                    (weight.values().as_ptr().add(at), cin, step),
                );
            }
        }
    }

    /// Every tap's view of every channel copied into one panel (column `c * taps + tap`, the
    /// weights' own order), then one product of depth `cin * taps`.
    fn stacked(&self, src: &[f32], weight: &[f32], dst: Accumulator) {
        let depth = self.shape.cin * self.shape.kernel * self.shape.kernel;
        let taps = self.shape.kernel * self.shape.kernel;
        let product = |panel: &mut Vec<f32>| {
            panel.resize(depth * self.len, 0.0);
            for (col, column) in panel.chunks_exact_mut(self.len).enumerate() {
                let at = self.view(col / taps, col % taps);
                column.copy_from_slice(&src[at..at + self.len]);
            }
            // SAFETY: lhs is the panel, len x depth, column stride len, its own allocation.
            // rhs reads weight[o*depth + k] for first <= o < first+n <= cout, k < depth,
            // inside `weight`. dst as in `per_tap`: this task's disjoint rectangle.
            unsafe {
                self.product(
                    (dst, false),
                    (panel.as_ptr(), self.len),
                    (weight.as_ptr().add(self.first * depth), depth, 1),
                );
            }
        };
        STACK.with(|panel| match panel.try_borrow_mut() {
            Ok(mut panel) => product(&mut panel),
            Err(_) => product(&mut Vec::new()),
        });
    }
}

thread_local! {
    /// A task's stacked panel, kept between tasks on a thread.
    static STACK: std::cell::RefCell<Vec<f32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The accumulated products on the laid-out width to the output: the extra columns dropped,
/// bias added, the activation applied. One channel a task when `parallel`.
fn finish(acc: &[f32], parts: Parts, (out, lay, ow): (&mut [f32], Layout, usize), parallel: bool) {
    use rayon::prelude::*;
    let width = lay.width;
    let channel = |(o, (src, dst)): (usize, (&[f32], &mut [f32]))| {
        let b = parts.bias.map_or(0.0, |b| b[o]);
        for (src_row, dst_row) in src.chunks_exact(width).zip(dst.chunks_exact_mut(ow)) {
            for (d, s) in dst_row.iter_mut().zip(src_row) {
                *d = parts.act.apply(s + b);
            }
        }
    };
    if parallel {
        let pairs = acc
            .par_chunks_exact(lay.pixels())
            .zip(out.par_chunks_exact_mut(lay.rows * ow));
        pairs.enumerate().for_each(channel);
    } else {
        let pairs = acc
            .chunks_exact(lay.pixels())
            .zip(out.chunks_exact_mut(lay.rows * ow));
        pairs.enumerate().for_each(channel);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_thread_gets_a_task() {
        let split = |pixels, cout, threads| {
            let s = Split::new(pixels, cout, threads, BLOCK);
            (s.block, s.blocks, s.group, s.groups)
        };
        // One thread: blocks of BLOCK, every channel.
        assert_eq!(split(100_000, 8, 1), (BLOCK, 98, 8, 1));
        assert_eq!(split(360, 64, 1), (368, 1, 64, 1));
        // Large images: even blocks of pixels.
        assert_eq!(split(5000, 16, 2), (BLOCK, 5, 16, 1));
        assert_eq!(split(1392, 32, 2), (704, 2, 32, 1));
        // Small ones: one block, the channels halved (the last group may be smaller).
        assert_eq!(split(72, 512, 2), (80, 1, 256, 2));
        assert_eq!(split(56, 5, 2), (64, 1, 3, 2));
        // Never an empty group.
        assert_eq!(split(3, 1, 4), (16, 1, 1, 1));
        // Smaller blocks where a stacked panel asks for them.
        let s = Split::new(5000, 16, 2, 227);
        assert_eq!((s.block, s.blocks, s.groups), (227, 23, 1));
    }
}
