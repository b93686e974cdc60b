//! Where each tap of a convolution reads its input, once the input is laid out for it: every
//! tap becomes one matrix over the laid-out planes at a fixed offset, whatever the stride.
//!
//! Stride 1 (3x3, padding 1): the planes are the input padded by one pixel; the output is
//! computed on the padded width, so output pixel `p = y * (W + 2) + x` of tap `(dy, dx)` reads
//! padded pixel `p + dy * (W + 2) + dx`. Stride 2: the padded input is split into its four pixel
//! phases (even and odd rows and columns), `P[a][b][i][j] = padded[2i + a][2j + b]`, and tap
//! `(dy, dx)` reads phase `(dy % 2, dx % 2)` shifted by `(dy / 2, dx / 2)`: the same fixed
//! offset on the phase's width (a 1x1 kernel reads phase (0, 0) alone).

/// Input channels times taps up to which the products stack the taps ([`Shape::stacks`]);
/// above it a panel would outgrow a core's L2 cache at useful block sizes.
pub(crate) const STACK_DEPTH: usize = 288;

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
    /// Input height.
    pub h: usize,
    /// Input width.
    pub w: usize,
    /// Kernel size, square.
    pub kernel: usize,
    /// Stride, the same both ways.
    pub stride: usize,
    /// Zero padding, the same on every side.
    pub pad: usize,
}

impl Shape {
    /// Whether the path handles this kernel, stride and padding: kernels up to 7 at stride 1
    /// or 2, padded by at most half the kernel, except a 1x1 at stride 1: that is one matrix
    /// product over the input as it lies, which burn's CPU backend already makes at full speed
    /// (`examples/conv_shapes.rs --path`).
    pub fn supported(kernel: usize, stride: usize, pad: usize) -> bool {
        (1..=7).contains(&kernel)
            && matches!(stride, 1 | 2)
            && 2 * pad <= kernel
            && (kernel, stride) != (1, 1)
    }

    /// Whether the products stack the taps' views of every input channel into one panel and
    /// make one product of depth `cin * k * k` (few input channels: per tap, each product would
    /// be shallow, a pass over the accumulator for a few columns), rather than one product per
    /// tap. A 1x1 kernel has one tap either way.
    pub fn stacks(&self) -> bool {
        self.kernel > 1 && self.cin * self.kernel * self.kernel <= STACK_DEPTH
    }

    /// Output height and width.
    pub fn out(&self) -> (usize, usize) {
        let size = |s: usize| (s + 2 * self.pad - self.kernel) / self.stride + 1;
        (size(self.h), size(self.w))
    }

    /// The input's layout for the taps.
    pub(crate) fn layout(&self) -> Layout {
        let (oh, ow) = self.out();
        let (k, s) = (self.kernel, self.stride);
        // How far a tap reaches past its output pixel, in laid-out pixels.
        let reach = (k - 1) / s;
        let width = ow + reach;
        Layout {
            phases: k.min(s),
            width,
            plane: (oh + reach) * width,
            rows: oh,
        }
    }
}

/// One image's input laid out for the taps: per channel `phases x phases` planes of
/// `plane` floats, rows of `width`; the output is computed on rows of the same width.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Layout {
    /// Pixel phases per axis (1 at stride 1 or for a 1x1 kernel, 2 for a 3x3 at stride 2).
    pub phases: usize,
    /// Width of a laid-out row, and of a computed output row.
    pub width: usize,
    /// Floats in one phase's plane.
    pub plane: usize,
    /// Output rows.
    pub rows: usize,
}

impl Layout {
    /// Floats between one input channel's planes and the next's.
    pub fn channel_stride(&self) -> usize {
        self.phases * self.phases * self.plane
    }

    /// Output pixels computed per output channel (on the laid-out width).
    pub fn pixels(&self) -> usize {
        self.rows * self.width
    }

    /// Where tap `(dy, dx)` of a kernel at `stride` starts reading, from the first channel's
    /// first plane.
    pub fn tap_offset(&self, stride: usize, dy: usize, dx: usize) -> usize {
        let phase = (dy % stride) * self.phases + dx % stride;
        phase * self.plane + (dy / stride) * self.width + dx / stride
    }

    /// Floats of the laid-out buffer for `cin` channels and a `kernel` at `stride`: every
    /// plane, and every float a tap reads (the furthest tap's view of the last channel, to its
    /// last computed pixel, may reach past the planes into zeroed slack).
    pub fn extent(&self, cin: usize, kernel: usize, stride: usize) -> usize {
        let taps = (0..kernel).flat_map(|dy| (0..kernel).map(move |dx| (dy, dx)));
        let furthest = taps.map(|(dy, dx)| self.tap_offset(stride, dy, dx)).max();
        let reach = (cin - 1) * self.channel_stride() + furthest.unwrap_or(0) + self.pixels();
        reach.max(cin * self.channel_stride())
    }

    /// `img` (one image, NCHW) laid out into `dst` (at least [`Layout::extent`] floats): the
    /// padding and whatever follows the planes zeroed, every other float written. One channel
    /// a task when `parallel`.
    pub fn arrange(&self, img: &[f32], dst: &mut [f32], shape: Shape, parallel: bool) {
        use rayon::prelude::*;
        let (h, w) = (shape.h, shape.w);
        let (planes, rest) = dst.split_at_mut(shape.cin * self.channel_stride());
        rest.fill(0.0);
        let channel = |(src, dst): (&[f32], &mut [f32])| {
            for (phase, plane) in dst.chunks_exact_mut(self.plane).enumerate() {
                let (a, b) = (phase / self.phases, phase % self.phases);
                self.arrange_phase(src, plane, (h, w), shape, (a, b));
            }
        };
        let stride = self.channel_stride();
        if parallel {
            let pairs = img
                .par_chunks_exact(h * w)
                .zip(planes.par_chunks_exact_mut(stride));
            pairs.for_each(channel);
        } else {
            let pairs = img.chunks_exact(h * w).zip(planes.chunks_exact_mut(stride));
            pairs.for_each(channel);
        }
    }

    /// Phase `(a, b)` of one channel: laid-out pixel `(i, j)` is input pixel
    /// `(s*i + a - pad, s*j + b - pad)`, zero outside the input.
    fn arrange_phase(
        &self,
        src: &[f32],
        plane: &mut [f32],
        (h, w): (usize, usize),
        shape: Shape,
        (a, b): (usize, usize),
    ) {
        let (s, pad) = (shape.stride, shape.pad);
        for (i, row) in plane.chunks_exact_mut(self.width).enumerate() {
            let Some(y) = (s * i + a).checked_sub(pad).filter(|&y| y < h) else {
                row.fill(0.0);
                continue;
            };
            let input = &src[y * w..(y + 1) * w];
            if s == 1 {
                // One contiguous run between the borders.
                let (left, inner) = row.split_at_mut(pad.saturating_sub(b));
                left.fill(0.0);
                let n = inner.len().min(w);
                inner[..n].copy_from_slice(&input[..n]);
                inner[n..].fill(0.0);
            } else {
                for (j, v) in row.iter_mut().enumerate() {
                    let x = (s * j + b).checked_sub(pad).filter(|&x| x < w);
                    *v = x.map_or(0.0, |x| input[x]);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(h: usize, w: usize, kernel: usize, stride: usize) -> Shape {
        let (n, cin, cout, pad) = (1, 2, 1, kernel / 2);
        Shape {
            n,
            cin,
            cout,
            h,
            w,
            kernel,
            stride,
            pad,
        }
    }

    #[test]
    fn outputs_have_pytorchs_sizes() {
        // floor((s + 2p - k) / stride) + 1
        assert_eq!(shape(7, 6, 3, 1).out(), (7, 6));
        assert_eq!(shape(7, 6, 3, 2).out(), (4, 3));
        assert_eq!(shape(7, 6, 1, 2).out(), (4, 3));
        assert_eq!(shape(1, 1, 3, 2).out(), (1, 1));
        let stem = Shape {
            pad: 0,
            ..shape(93, 163, 4, 1)
        };
        assert_eq!(stem.out(), (90, 160));
    }

    #[test]
    fn every_tap_reads_the_pixel_it_should() {
        // Input pixel values encode their position (channel * 1000 + y * 50 + x + 1), so each
        // laid-out read can be checked against the convolution's definition.
        let cases = [
            (7, 6, 3, 1, 1),
            (7, 6, 3, 2, 1),
            (6, 9, 3, 2, 1),
            (5, 4, 1, 2, 0),
        ];
        let more = [(7, 8, 4, 1, 0), (9, 7, 5, 2, 2), (6, 6, 2, 1, 0)];
        for (h, w, kernel, stride, pad) in cases.into_iter().chain(more) {
            let s = Shape {
                pad,
                ..shape(h, w, kernel, stride)
            };
            let img: Vec<f32> = (0..s.cin * h * w)
                .map(|i| ((i / (h * w)) * 1000 + (i % (h * w)) / w * 50 + i % w + 1) as f32)
                .collect();
            let lay = s.layout();
            let mut buf = vec![f32::NAN; lay.extent(s.cin, kernel, stride) + 3];
            lay.arrange(&img, &mut buf, s, false);
            let (oh, ow) = s.out();
            for c in 0..s.cin {
                for (dy, dx) in (0..kernel).flat_map(|dy| (0..kernel).map(move |dx| (dy, dx))) {
                    for (y, x) in (0..oh).flat_map(|y| (0..ow).map(move |x| (y, x))) {
                        let at = c * lay.channel_stride()
                            + lay.tap_offset(stride, dy, dx)
                            + y * lay.width
                            + x;
                        let (iy, ix) = ((stride * y + dy) as isize, (stride * x + dx) as isize);
                        let (iy, ix) = (iy - pad as isize, ix - pad as isize);
                        let inside = (0..h as isize).contains(&iy) && (0..w as isize).contains(&ix);
                        let want = if inside {
                            img[c * h * w + iy as usize * w + ix as usize]
                        } else {
                            0.0
                        };
                        assert_eq!(buf[at], want, "{s:?} c{c} tap {dy},{dx} out {y},{x}");
                    }
                }
            }
        }
    }
}
