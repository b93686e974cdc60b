//! The CPU's inference path for max pooling: the ResNet stem's 3x3 stride-2 pool (the
//! attention model and the policy) and the detector's 2x2 downsampling and SPP pools (5, 9, 13
//! at stride 1). burn's CPU backend pools one output at a time with integer divisions in its
//! index arithmetic and a NaN check per comparison: about 12 ms of the paper policy's 140 ms
//! frame went to its one stem pool (docs/performance.md, section 10). Here a window's max is
//! taken in two passes, along rows then along columns, each a run of element-wise maxima over
//! whole rows that the compiler vectorises.

use crate::host::{self, Host};
use burn::nn::pool::MaxPool2d;
use burn::nn::PaddingConfig2d;
use burn::tensor::{Device, Tensor};

/// `pool(x)`, through the two-pass path where [`applies`] says so, burn's pool elsewhere
/// (training, the GPU, other configurations). The input's buffer is read where it lies
/// ([`crate::host`]).
pub fn max_pool(pool: &MaxPool2d, x: Tensor<4>) -> Tensor<4> {
    let Some(window) = Window::of(pool, &x) else {
        return pool.forward(x);
    };
    let [n, c, h, w] = x.dims();
    let device = x.device();
    let Some(src) = Host::of(&x) else {
        return pool.forward(x);
    };
    drop(x);
    let (oh, ow) = window.out(h, w);
    let out = pooled(src.values(), (n * c, h, w), window);
    host::tensor(out, [n, c, oh, ow], &device)
}

/// Whether [`max_pool`] takes the two-pass path for `pool` on `x`: a square kernel, the same
/// stride both ways, the same padding on every side (at most half the kernel, as burn
/// requires), no dilation, floor rounding, on burn's CPU backend (flex) outside autodiff.
pub fn applies(pool: &MaxPool2d, x: &Tensor<4>) -> bool {
    Window::of(pool, x).is_some()
}

/// A square pooling window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Window {
    kernel: usize,
    stride: usize,
    pad: usize,
}

impl Window {
    fn of(pool: &MaxPool2d, x: &Tensor<4>) -> Option<Self> {
        let [kh, kw] = pool.kernel_size;
        let [sy, sx] = pool.stride;
        let pad = match pool.padding {
            PaddingConfig2d::Explicit(t, l, b, r) if [l, b, r] == [t; 3] => t,
            PaddingConfig2d::Valid => 0,
            _ => return None,
        };
        let [_, _, h, w] = x.dims();
        let device = x.device();
        let plain = pool.dilation == [1, 1] && !pool.ceil_mode;
        let fits = kh > 0 && sy > 0 && 2 * pad <= kh && h + 2 * pad >= kh && w + 2 * pad >= kh;
        let cpu = !device.is_autodiff() && device == Device::flex();
        (kh == kw && sy == sx && plain && fits && cpu).then_some(Self {
            kernel: kh,
            stride: sy,
            pad,
        })
    }

    /// Output height and width (floor rounding).
    fn out(&self, h: usize, w: usize) -> (usize, usize) {
        let size = |s: usize| (s + 2 * self.pad - self.kernel) / self.stride + 1;
        (size(h), size(w))
    }

    /// The outputs `o` (of `outs`) whose window's offset `d` lands inside a line of `len`:
    /// `0 <= o * stride + d - pad < len`.
    fn inside(&self, d: usize, len: usize, outs: usize) -> std::ops::Range<usize> {
        let lo = self.pad.saturating_sub(d).div_ceil(self.stride);
        let hi = (len + self.pad).saturating_sub(d).div_ceil(self.stride);
        lo..hi.min(outs).max(lo)
    }
}

/// Every plane of `src` (`planes` of `h x w`) pooled; one plane a task when rayon's pool has
/// more than one thread.
fn pooled(src: &[f32], (planes, h, w): (usize, usize, usize), window: Window) -> Vec<f32> {
    use rayon::prelude::*;
    let (oh, ow) = window.out(h, w);
    let mut out = vec![f32::NEG_INFINITY; planes * oh * ow];
    let one = |(plane, dst): (&[f32], &mut [f32])| {
        let mut rows = vec![f32::NEG_INFINITY; h * ow];
        // Along rows: every input row to its output columns.
        for (src_row, row) in plane.chunks_exact(w).zip(rows.chunks_exact_mut(ow)) {
            for dx in 0..window.kernel {
                let cols = window.inside(dx, w, ow);
                if cols.is_empty() {
                    continue;
                }
                let first = cols.start * window.stride + dx - window.pad;
                let taken = src_row[first..].iter().step_by(window.stride);
                for (m, &v) in row[cols].iter_mut().zip(taken) {
                    *m = larger(*m, v);
                }
            }
        }
        // Along columns: the row maxima to the output rows (`dst` starts at minus infinity).
        for (oy, dst_row) in dst.chunks_exact_mut(ow).enumerate() {
            for dy in 0..window.kernel {
                if !window.inside(dy, h, oh).contains(&oy) {
                    continue;
                }
                let y = oy * window.stride + dy - window.pad;
                for (m, &v) in dst_row.iter_mut().zip(&rows[y * ow..(y + 1) * ow]) {
                    *m = larger(*m, v);
                }
            }
        }
    };
    if rayon::current_num_threads() > 1 && planes > 1 {
        let pairs = src
            .par_chunks_exact(h * w)
            .zip(out.par_chunks_exact_mut(oh * ow));
        pairs.for_each(one);
    } else {
        let pairs = src.chunks_exact(h * w).zip(out.chunks_exact_mut(oh * ow));
        pairs.for_each(one);
    }
    out
}

/// The larger of a running maximum and a value, as one `maxps` lane (a NaN value is skipped;
/// the running maximum starts at minus infinity and is never NaN).
#[inline]
fn larger(m: f32, v: f32) -> f32 {
    if v > m {
        v
    } else {
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::pool::MaxPool2dConfig;
    use burn::tensor::Distribution;

    fn pool(k: usize, s: usize, p: usize) -> MaxPool2d {
        MaxPool2dConfig::new([k, k])
            .with_strides([s, s])
            .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
            .init()
    }

    /// burn's pool against the two-pass path: the models' pools, odd sizes, a batch of two.
    fn check_against_burn() {
        let device = Device::flex();
        let pools = [
            (3, 2, 1),
            (2, 2, 0),
            (5, 1, 2),
            (9, 1, 4),
            (13, 1, 6),
            (3, 1, 0),
        ];
        for (n, c, h, w) in [(1, 3, 45, 80), (2, 2, 13, 7), (1, 1, 14, 14)] {
            let x = Tensor::<4>::random([n, c, h, w], Distribution::Normal(0.0, 1.0), &device);
            for (k, s, p) in pools {
                let pool = pool(k, s, p);
                let case = format!("{n}x{c}x{h}x{w}, kernel {k}, stride {s}, padding {p}");
                assert!(applies(&pool, &x), "{case}");
                let want = pool.forward(x.clone());
                let got = max_pool(&pool, x.clone());
                assert_eq!(got.dims(), want.dims(), "{case}");
                let diff = (got - want).abs().max().into_scalar::<f32>();
                assert_eq!(diff, 0.0, "{case}");
            }
        }
    }

    #[test]
    fn pools_what_burn_pools() {
        check_against_burn();
    }

    #[test]
    fn pools_what_burn_pools_on_two_threads() {
        let threads = rayon::ThreadPoolBuilder::new().num_threads(2).build();
        threads
            .expect("a pool of two threads")
            .install(check_against_burn);
    }

    #[test]
    fn other_pools_are_left_to_burn() {
        let device = Device::flex();
        let x = Tensor::<4>::random([1, 2, 9, 9], Distribution::Normal(0.0, 1.0), &device);
        let rejected = [
            MaxPool2dConfig::new([3, 2]).init(),
            MaxPool2dConfig::new([3, 3]).with_strides([1, 2]).init(),
            MaxPool2dConfig::new([3, 3]).with_dilation([2, 2]).init(),
            MaxPool2dConfig::new([2, 2]).with_ceil_mode(true).init(),
            MaxPool2dConfig::new([3, 3])
                .with_padding(PaddingConfig2d::Explicit(1, 0, 1, 0))
                .init(),
        ];
        for pool in rejected {
            assert!(!applies(&pool, &x), "{pool:?}");
            let want = pool.forward(x.clone());
            let got = max_pool(&pool, x.clone());
            assert_eq!((got - want).abs().max().into_scalar::<f32>(), 0.0);
        }
        let training = device.autodiff();
        let xa = Tensor::<4>::random([1, 2, 9, 9], Distribution::Normal(0.0, 1.0), &training);
        assert!(!applies(&pool(3, 2, 1), &xa));
    }
}
