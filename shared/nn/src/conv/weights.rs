//! A convolution's weights in the order its products read them. burn (like PyTorch) stores
//! `[cout, cin, k, k]`: one tap's matrix then has its input channels `k * k` floats apart, and
//! gemm copies a matrix strided that way into its own packed layout before every product. At
//! the last ResNet stages (512 channels on a few dozen pixels) that is a pass over megabytes
//! of weights per layer and frame: about a tenth of the paper policy's frame
//! (docs/performance.md, section 11). Arranged tap-major, `[k * k, cout, cin]`, each tap's
//! matrix has its channels contiguous, which gemm reads where it lies.
//!
//! A module's weights are the same buffer frame after frame, so the arrangement is made once
//! per buffer and kept ([`arranged`]). The cache holds a weak reference to the buffer: it never
//! keeps weights alive, and while it exists burn cannot write the buffer in place (burn's CPU
//! backend writes a tensor's buffer only through `Arc::get_mut`, which a weak reference
//! refuses, or `Arc::make_mut`, which then moves the values to a new buffer), so an entry whose
//! buffer is alive always holds that buffer's values.

use super::geometry::Shape;
use crate::host::Host;
use std::sync::{Arc, Mutex, Weak};

/// A convolution's weights, in one of the two orders the products read.
#[derive(Debug, Clone, Copy)]
pub enum Weights<'a> {
    /// `[cout, cin, k, k]`, burn's and PyTorch's order; every shape takes it.
    Burn(&'a [f32]),
    /// `[k * k, cout, cin]` ([`tap_major`]); only the shapes that make one product per tap
    /// (those that do not [stack](Shape::stacks)) take it.
    TapMajor(&'a [f32]),
}

impl Weights<'_> {
    /// The weights, in their order.
    pub fn values(&self) -> &[f32] {
        match self {
            Self::Burn(w) | Self::TapMajor(w) => w,
        }
    }

    /// Where the weight of output channel `o`, input channel 0 and tap `tap` lies, and the
    /// floats between one input channel's weight and the next's (output channels lie
    /// `cin` times that apart, in both orders).
    pub(crate) fn tap(&self, shape: &Shape, o: usize, tap: usize) -> (usize, usize) {
        let taps = shape.kernel * shape.kernel;
        match self {
            Self::Burn(_) => (o * shape.cin * taps + tap, taps),
            Self::TapMajor(_) => ((tap * shape.cout + o) * shape.cin, 1),
        }
    }
}

/// `weight` (`[cout, cin, k, k]`) rearranged to `[k * k, cout, cin]`.
pub fn tap_major(weight: &[f32], shape: &Shape) -> Vec<f32> {
    let (cout, cin, taps) = (shape.cout, shape.cin, shape.kernel * shape.kernel);
    assert_eq!(
        weight.len(),
        cout * cin * taps,
        "weight does not match {shape:?}"
    );
    let mut out = vec![0.0; weight.len()];
    for (tap, dst) in out.chunks_exact_mut(cout * cin).enumerate() {
        for (d, s) in dst.iter_mut().zip(weight.iter().skip(tap).step_by(taps)) {
            *d = *s;
        }
    }
    out
}

/// One buffer's arrangement.
struct Entry {
    buffer: Weak<burn::tensor::Bytes>,
    /// Where the weights start in the buffer, and the shape they were arranged for.
    start: usize,
    shape: (usize, usize, usize),
    arranged: Arc<[f32]>,
}

/// Arrangements kept per weight buffer.
pub(crate) struct Cache {
    entries: Mutex<Vec<Entry>>,
}

impl Cache {
    pub(crate) const fn new() -> Self {
        Self {
            entries: Mutex::new(Vec::new()),
        }
    }

    /// `weight` tap-major for `shape`, arranged on the first call for its buffer and kept
    /// while the buffer lives. Entries of buffers that died are dropped at the next miss.
    pub(crate) fn tap_major(&self, weight: &Host, shape: &Shape) -> Arc<[f32]> {
        let (buffer, start) = weight.buffer();
        let key = (shape.cout, shape.cin, shape.kernel);
        let same = |e: &Entry| {
            Weak::as_ptr(&e.buffer) == Arc::as_ptr(&buffer) && e.start == start && e.shape == key
        };
        let lock = || self.entries.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(e) = lock().iter().find(|e| same(e)) {
            return Arc::clone(&e.arranged);
        }
        let arranged: Arc<[f32]> = tap_major(weight.values(), shape).into();
        let mut entries = lock();
        entries.retain(|e| e.buffer.strong_count() > 0);
        if let Some(e) = entries.iter().find(|e| same(e)) {
            // Another thread arranged it meanwhile.
            return Arc::clone(&e.arranged);
        }
        entries.push(Entry {
            buffer: Arc::downgrade(&buffer),
            start,
            shape: key,
            arranged: Arc::clone(&arranged),
        });
        arranged
    }

    /// Entries kept (for tests).
    #[cfg(test)]
    fn len(&self) -> usize {
        self.entries.lock().map_or(0, |e| e.len())
    }
}

/// The process's arrangements.
static CACHE: Cache = Cache::new();

/// `weight` in the order the products read fastest for `shape`: tap-major, from the
/// process-wide cache, where they make one product per tap; `None` (burn's order as it lies)
/// where the shape stacks its taps or has one tap.
pub fn arranged(weight: &Host, shape: &Shape) -> Option<Arc<[f32]>> {
    (shape.kernel > 1 && !shape.stacks()).then(|| CACHE.tap_major(weight, shape))
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, Distribution, Tensor};

    fn shape(cout: usize, cin: usize, kernel: usize) -> Shape {
        Shape {
            n: 1,
            cin,
            cout,
            h: 8,
            w: 8,
            kernel,
            stride: 1,
            pad: kernel / 2,
        }
    }

    #[test]
    fn tap_major_puts_each_weight_where_tap_says() {
        let s = shape(3, 5, 3);
        let burn: Vec<f32> = (0..3 * 5 * 9).map(|i| i as f32).collect();
        let tm = tap_major(&burn, &s);
        for (o, c, tap) in
            (0..3).flat_map(|o| (0..5).flat_map(move |c| (0..9).map(move |t| (o, c, t))))
        {
            let want = burn[(o * 5 + c) * 9 + tap];
            let (at, step) = Weights::Burn(&burn).tap(&s, o, tap);
            assert_eq!(burn[at + c * step], want);
            let (at, step) = Weights::TapMajor(&tm).tap(&s, o, tap);
            assert_eq!(tm[at + c * step], want, "o{o} c{c} tap{tap}");
        }
    }

    #[test]
    fn one_arrangement_per_buffer_while_it_lives() {
        let cache = Cache::new();
        let device = Device::flex();
        let s = shape(4, 40, 3);
        let w = Tensor::<4>::random([4, 40, 3, 3], Distribution::Normal(0.0, 1.0), &device);
        let host = Host::of(&w).expect("f32 on flex");
        let first = cache.tap_major(&host, &s);
        assert_eq!(&first[..], &tap_major(host.values(), &s)[..]);
        // The same tensor read again (a module's weight, next frame): the same arrangement.
        let again = cache.tap_major(&Host::of(&w).expect("f32 on flex"), &s);
        assert!(Arc::ptr_eq(&first, &again));
        assert_eq!(cache.len(), 1);
        // Other values in another buffer: their own arrangement.
        let other = w.clone() * 2.0;
        let second = cache.tap_major(&Host::of(&other).expect("f32 on flex"), &s);
        assert!(!Arc::ptr_eq(&first, &second));
        assert_eq!(second[0], 2.0 * first[0]);
        assert_eq!(cache.len(), 2);
        // Dropped weights leave at the next miss.
        drop((w, host, other));
        let third = Tensor::<4>::ones([4, 40, 3, 3], &device);
        cache.tap_major(&Host::of(&third).expect("f32 on flex"), &s);
        assert_eq!(cache.len(), 1);
    }

    #[test]
    fn stacked_and_single_tap_shapes_keep_burns_order() {
        let device = Device::flex();
        let w = Tensor::<4>::ones([8, 4, 3, 3], &device);
        let host = Host::of(&w).expect("f32 on flex");
        assert!(shape(8, 4, 3).stacks());
        assert!(arranged(&host, &shape(8, 4, 3)).is_none());
        let w1 = Tensor::<4>::ones([8, 4, 1, 1], &device);
        assert!(arranged(&Host::of(&w1).expect("f32 on flex"), &shape(8, 4, 1)).is_none());
        let big = Tensor::<4>::ones([8, 64, 3, 3], &device);
        assert!(arranged(&Host::of(&big).expect("f32 on flex"), &shape(8, 64, 3)).is_some());
    }
}
