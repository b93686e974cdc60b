//! The inference form of a 3x3, stride-1, padding-1 convolution on the CPU, the most common
//! layer of every model here (the attention model's U-Net++ decoder is mostly these, at 8 to 80
//! channels). burn's CPU backend runs it as a tiled im2col (nine copies of the input, each tile's
//! buffer allocated and zeroed, from an NHWC copy of the input) then a gemm, then a scatter of
//! each tile's result: at these channel counts the copies cost about as much as the products
//! (docs/performance.md). Here the input is padded once and each of the nine taps is one
//! accumulating gemm (the `gemm` crate burn links) that reads the padded input in place through
//! a shifted view: no im2col, no layout change, NCHW in and out.
//!
//! The trick that makes a tap a plain matrix: the output is computed on the padded width, so
//! output pixel `p = y * (W + 2) + x` of tap `(dy, dx)` reads padded pixel `p + dy * (W + 2) + dx`
//! of every channel, one fixed offset for all pixels; the two extra columns of each row are
//! dropped when bias (and the activation, where the caller fuses it) are applied.

use burn::nn::conv::Conv2d;
use burn::nn::PaddingConfig2d;
use burn::tensor::{Device, Tensor, TensorData};

/// Output pixels of one block of gemm calls: the block's nine accumulations stay in cache
/// (64 channels x 1024 pixels = 256 KiB).
const BLOCK: usize = 1024;

/// The shape of one convolution's input and output, checked against the data before any
/// pointer is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    /// Images in the batch.
    pub n: usize,
    /// Input channels.
    pub cin: usize,
    /// Output channels.
    pub cout: usize,
    /// Height of input and output.
    pub h: usize,
    /// Width of input and output.
    pub w: usize,
}

impl Shape {
    /// Padded width and plane size.
    fn padded(&self) -> (usize, usize) {
        let pw = self.w + 2;
        (pw, (self.h + 2) * pw)
    }
}

/// The activation applied in the convolution's last pass, so it costs no pass of its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activation {
    /// None: the convolution's output as it is.
    Identity,
    /// max(x, 0).
    Relu,
    /// x for x >= 0, slope * x below (YOLO's LeakyReLU, slope 0.1).
    Leaky(f32),
}

impl Activation {
    /// The activation of a tensor, as burn computes it.
    pub fn on(self, y: Tensor<4>) -> Tensor<4> {
        match self {
            Self::Identity => y,
            Self::Relu => burn::tensor::activation::relu(y),
            Self::Leaky(slope) => burn::tensor::activation::leaky_relu(y, f64::from(slope)),
        }
    }

    /// The activation of one value.
    #[inline]
    pub fn apply(self, v: f32) -> f32 {
        match self {
            Self::Identity => v,
            Self::Relu => v.max(0.0),
            Self::Leaky(slope) => {
                if v >= 0.0 {
                    v
                } else {
                    slope * v
                }
            }
        }
    }
}

/// `x` (`[n, cin, h, w]`, NCHW) convolved with `weight` (`[cout, cin, 3, 3]`, burn's and
/// PyTorch's layout), stride 1, zero padding 1, plus `bias`, then `act`, in one pass. Panics if
/// the slices do not match `shape` (a programming error: the callers take all three from
/// tensors of that shape).
pub fn conv3x3(
    x: &[f32],
    weight: &[f32],
    bias: Option<&[f32]>,
    shape: Shape,
    act: Activation,
) -> Vec<f32> {
    let Shape { n, cin, cout, h, w } = shape;
    assert_eq!(x.len(), n * cin * h * w, "input does not match {shape:?}");
    assert_eq!(
        weight.len(),
        cout * cin * 9,
        "weight does not match {shape:?}"
    );
    if let Some(b) = bias {
        assert_eq!(b.len(), cout, "bias does not match {shape:?}");
    }
    let (pw, plane) = shape.padded();
    let pixels = h * pw;
    let mut out = vec![0.0f32; n * cout * h * w];
    let mut run = |(padded, acc): &mut (Vec<f32>, Vec<f32>)| {
        // Two floats of slack: the last tap's view of the last channel reaches 2 past the
        // plane. `pad` zeroes the borders and the slack.
        padded.resize(cin * plane + 2, 0.0);
        // Never read before the first tap writes it.
        acc.resize(cout * pixels, 0.0);
        convolve(
            x,
            weight,
            bias,
            shape,
            act,
            (padded, &mut acc[..cout * pixels]),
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
    /// The padded input and the accumulator, kept between calls: a model's convolutions run
    /// one after another on a thread, and fresh buffers of this size cost page faults.
    static SCRATCH: std::cell::RefCell<(Vec<f32>, Vec<f32>)> = const {
        std::cell::RefCell::new((Vec::new(), Vec::new()))
    };
}

/// The accumulator's pointer, shared by the threads that write disjoint blocks of it.
#[derive(Clone, Copy)]
struct Accumulator(*mut f32);

// SAFETY: the blocks of `convolve` write disjoint rows of the accumulator, which outlives them.
unsafe impl Send for Accumulator {}
unsafe impl Sync for Accumulator {}

impl Accumulator {
    /// The pointer (a method, so closures capture the whole `Send` wrapper, not the field).
    fn at(self, offset: usize) -> *mut f32 {
        // SAFETY: callers stay inside the accumulator (see `convolve`).
        unsafe { self.0.add(offset) }
    }
}

/// Pixels below which a block is not split further for more threads: its output channels are
/// split instead, so that no two threads pack the same weights.
const MIN_BLOCK: usize = 256;

/// How one image's products are cut into tasks: blocks of pixels and, where there are fewer
/// blocks than threads, groups of output channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Split {
    /// Pixels per block (the last may have fewer).
    block: usize,
    /// Blocks of pixels.
    blocks: usize,
    /// Output channels per group (the last may have fewer).
    group: usize,
    /// Groups of output channels.
    groups: usize,
}

impl Split {
    /// Blocks of at most [`BLOCK`] pixels, as even as the pool's threads want them (a multiple
    /// of gemm's 16-row kernel) down to [`MIN_BLOCK`]; below it, one block and the output
    /// channels split among the threads.
    fn new(pixels: usize, cout: usize, threads: usize) -> Self {
        let threads = threads.max(1);
        let even = pixels.div_ceil(threads).next_multiple_of(16);
        let (block, groups) = if threads == 1 || even >= MIN_BLOCK {
            (BLOCK.min(even), 1)
        } else {
            let block = BLOCK.min(pixels.next_multiple_of(16));
            (
                block,
                threads.div_ceil(pixels.div_ceil(block)).min(cout.max(1)),
            )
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

/// [`conv3x3`] with its scratch buffers. The tasks of [`Split`] are independent: with more than
/// one thread in the pool they run in parallel, each a serial gemm (gemm's own threading splits
/// these small products worse).
fn convolve(
    x: &[f32],
    weight: &[f32],
    bias: Option<&[f32]>,
    shape: Shape,
    act: Activation,
    (padded, acc): (&mut [f32], &mut [f32]),
    out: &mut [f32],
) {
    use rayon::prelude::*;
    let Shape {
        cin, cout, h, w, ..
    } = shape;
    let (pw, plane) = shape.padded();
    let pixels = h * pw;
    assert!(padded.len() > cin * plane + 1 && acc.len() == cout * pixels);
    let threads = rayon::current_num_threads();
    let split = Split::new(pixels, cout, threads);
    let tasks = split.blocks * split.groups;
    for (img, out_img) in x
        .chunks_exact(cin * h * w)
        .zip(out.chunks_exact_mut(cout * h * w))
    {
        pad(img, padded, shape, threads > 1);
        let (src, dst) = (&*padded, Accumulator(acc.as_mut_ptr()));
        let one = |task: usize| {
            let start = (task / split.groups) * split.block;
            let len = split.block.min(pixels - start);
            let first = (task % split.groups) * split.group;
            let n = split.group.min(cout - first);
            for tap in 0..9 {
                let offset = (tap / 3) * pw + tap % 3 + start;
                // SAFETY: lhs reads rows start..start+len (stride 1) of columns 0..cin (stride
                // plane) from `offset`: at most (cin-1)*plane + 2*pw + 2 + pixels - 1
                // = cin*plane + 1 < padded.len(). rhs reads weight[o*cin*9 + c*9 + tap] for
                // first <= o < first+n <= cout, c < cin, inside `weight` (length checked by
                // conv3x3). dst writes rows start..start+len of columns first..first+n (stride
                // pixels) of `acc`, length cout*pixels (asserted above): tasks write disjoint
                // rectangles. None alias the others: three separate allocations.
                unsafe {
                    gemm::gemm(
                        len,
                        n,
                        cin,
                        dst.at(first * pixels + start),
                        pixels as isize,
                        1,
                        tap > 0,
                        src.as_ptr().add(offset),
                        plane as isize,
                        1,
                        weight.as_ptr().add(first * cin * 9 + tap),
                        (cin * 9) as isize,
                        9,
                        1.0,
                        1.0,
                        false,
                        false,
                        false,
                        gemm::Parallelism::None,
                    );
                }
            }
        };
        if threads > 1 && tasks > 1 {
            (0..tasks).into_par_iter().for_each(one);
        } else {
            (0..tasks).for_each(one);
        }
        finish(acc, bias, (out_img, shape), act, threads > 1);
    }
}

/// One image's channels copied into the middle of one-pixel-wider planes, the borders (and
/// whatever follows the last plane) zeroed: the buffer is reused, only its borders are
/// written here besides the copy. One channel a task when `parallel`.
fn pad(img: &[f32], padded: &mut [f32], shape: Shape, parallel: bool) {
    use rayon::prelude::*;
    let (pw, plane) = shape.padded();
    let (h, w) = (shape.h, shape.w);
    let (planes, rest) = padded.split_at_mut(shape.cin * plane);
    rest.fill(0.0);
    let channel = |(src, dst): (&[f32], &mut [f32])| {
        let (top, below) = dst.split_at_mut(pw);
        let (rows, bottom) = below.split_at_mut(h * pw);
        top.fill(0.0);
        bottom.fill(0.0);
        for (row, dst_row) in src.chunks_exact(w).zip(rows.chunks_exact_mut(pw)) {
            dst_row[0] = 0.0;
            dst_row[1..=w].copy_from_slice(row);
            dst_row[w + 1] = 0.0;
        }
    };
    if parallel {
        let pairs = img
            .par_chunks_exact(h * w)
            .zip(planes.par_chunks_exact_mut(plane));
        pairs.for_each(channel);
    } else {
        img.chunks_exact(h * w)
            .zip(planes.chunks_exact_mut(plane))
            .for_each(channel);
    }
}

/// The accumulated products on the padded width to the output: the two extra columns dropped,
/// bias added, `act` applied. One channel a task when `parallel`.
fn finish(
    acc: &[f32],
    bias: Option<&[f32]>,
    (out, shape): (&mut [f32], Shape),
    act: Activation,
    parallel: bool,
) {
    use rayon::prelude::*;
    let (pw, _) = shape.padded();
    let (h, w) = (shape.h, shape.w);
    let channel = |(o, (src, dst)): (usize, (&[f32], &mut [f32]))| {
        let b = bias.map_or(0.0, |b| b[o]);
        for (src_row, dst_row) in src.chunks_exact(pw).zip(dst.chunks_exact_mut(w)) {
            for (d, s) in dst_row.iter_mut().zip(src_row) {
                *d = act.apply(s + b);
            }
        }
    };
    if parallel {
        let pairs = acc
            .par_chunks_exact(h * pw)
            .zip(out.par_chunks_exact_mut(h * w));
        pairs.enumerate().for_each(channel);
    } else {
        let pairs = acc.chunks_exact(h * pw).zip(out.chunks_exact_mut(h * w));
        pairs.enumerate().for_each(channel);
    }
}

/// `act(conv(x))`, through [`conv3x3`] where it applies: a 3x3, stride-1, padding-1,
/// ungrouped, undilated convolution of f32 data on burn's CPU backend (flex) outside autodiff;
/// burn's own convolution and activation everywhere else (training, the GPU, other shapes).
/// The input is taken by value so that its buffer is read where it lies (burn copies a
/// tensor's data out only when something else holds it too).
pub fn forward(conv: &Conv2d, x: Tensor<4>, act: Activation) -> Tensor<4> {
    if !applies(conv, &x) {
        return act.on(conv.forward(x));
    }
    let [cout, cin, _, _] = conv.weight.dims();
    let [n, _, h, w] = x.dims();
    let device = x.device();
    let data = x.into_data();
    let weight = conv.weight.val().into_data();
    let bias = conv.bias.as_ref().map(|b| b.val().into_data());
    let slices = (
        data.as_slice::<f32>(),
        weight.as_slice::<f32>(),
        bias.as_ref().map(|b| b.as_slice::<f32>()).transpose(),
    );
    let (Ok(x), Ok(weight), Ok(bias)) = slices else {
        // Not f32 (a half-precision model): burn's convolution, on the data as it was.
        return act.on(conv.forward(Tensor::from_data(data, &device)));
    };
    let shape = Shape { n, cin, cout, h, w };
    let out = conv3x3(x, weight, bias, shape, act);
    Tensor::from_data(TensorData::new(out, [n, cout, h, w]), &device)
}

/// Whether [`forward`] takes the fast path for `conv` on `x` (for tests and benchmarks).
pub fn applies(conv: &Conv2d, x: &Tensor<4>) -> bool {
    let [_, cin, kh, kw] = conv.weight.dims();
    let plain = conv.stride == [1, 1] && conv.dilation == [1, 1] && conv.groups == 1;
    let padded = matches!(conv.padding, PaddingConfig2d::Explicit(1, 1, 1, 1));
    let device = x.device();
    let [_, c, _, _] = x.dims();
    (kh, kw) == (3, 3)
        && plain
        && padded
        && c == cin
        && !device.is_autodiff()
        && device == Device::flex()
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::conv::Conv2dConfig;
    use burn::tensor::Distribution;

    /// burn's convolution and activation against the fast path, for each shape in turn on the
    /// calling thread (the largest first, so the smaller ones reuse its dirty scratch buffers).
    fn check_against_burn() {
        let device = Device::flex();
        // More pixels than a block; one channel and one pixel; odd sizes, a batch of two.
        for (cin, cout, h, w, n) in [(16, 24, 40, 37, 1), (1, 1, 1, 1, 1), (3, 5, 7, 6, 2)] {
            let conv = Conv2dConfig::new([cin, cout], [3, 3])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(&device);
            let x = Tensor::<4>::random([n, cin, h, w], Distribution::Normal(0.0, 1.0), &device);
            for act in [
                Activation::Identity,
                Activation::Relu,
                Activation::Leaky(0.1),
            ] {
                let want = act.on(conv.forward(x.clone()));
                assert!(applies(&conv, &x));
                let got = forward(&conv, x.clone(), act);
                assert_eq!(got.dims(), want.dims());
                let size = want.clone().abs().max().into_scalar::<f32>();
                let diff = (got - want).abs().max().into_scalar::<f32>();
                assert!(
                    diff <= 1e-5 * size.max(1.0),
                    "{cin}->{cout} {w}x{h} {act:?}: {diff}"
                );
            }
        }
    }

    #[test]
    fn computes_what_burn_computes() {
        check_against_burn();
    }

    #[test]
    fn computes_what_burn_computes_on_two_threads() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build();
        pool.expect("a pool of two threads")
            .install(check_against_burn);
    }

    #[test]
    fn convolutions_inside_parallel_tasks_each_get_buffers() {
        use rayon::prelude::*;
        // A thread waiting inside one convolution's blocks may run another task's convolution.
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build();
        pool.expect("a pool of two threads").install(|| {
            (0..4).into_par_iter().for_each(|_| check_against_burn());
        });
    }

    #[test]
    fn every_thread_gets_a_task() {
        let split = |pixels, cout, threads| {
            let s = Split::new(pixels, cout, threads);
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
    }

    #[test]
    fn other_convolutions_are_left_to_burn() {
        let device = Device::flex();
        let x = Tensor::<4>::random([1, 4, 9, 9], Distribution::Normal(0.0, 1.0), &device);
        let strided = Conv2dConfig::new([4, 4], [3, 3])
            .with_stride([2, 2])
            .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
            .init(&device);
        let unpadded = Conv2dConfig::new([4, 4], [3, 3]).init(&device);
        let one = Conv2dConfig::new([4, 4], [1, 1]).init(&device);
        for conv in [strided, unpadded, one] {
            assert!(!applies(&conv, &x));
        }
        let training = device.autodiff();
        let trained = Conv2dConfig::new([4, 4], [3, 3])
            .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
            .init(&training);
        let xa = Tensor::<4>::random([1, 4, 9, 9], Distribution::Normal(0.0, 1.0), &training);
        assert!(!applies(&trained, &xa));
    }
}
