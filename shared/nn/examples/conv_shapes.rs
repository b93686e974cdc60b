//! burn's `conv2d` at the layer shapes of our models, alone: the minimal reproduction behind
//! `docs/performance.md` (which shapes run slowly on the CPU backend, and why). One thread with
//! `RAYON_NUM_THREADS=1`; compare `cargo run --release --example conv_shapes -p gazeflow-nn`
//! with the dev profile's build of the same example.

use burn::module::Module;
use burn::nn::conv::Conv2dConfig;
use burn::nn::PaddingConfig2d;
use burn::tensor::{Device, Distribution, Tensor};
use gazeflow_nn::conv::Activation;
use gazeflow_nn::resnet::{Depth, ResNet};
use std::time::Instant;

/// One convolution: name, input channels, output channels, kernel, stride, input height, width.
type Shape = (&'static str, usize, usize, usize, usize, usize, usize);

const SHAPES: [Shape; 10] = [
    ("policy small stem", 3, 16, 7, 2, 90, 160),
    ("  same, 4 channels in", 4, 16, 7, 2, 90, 160),
    ("  same, 5 channels in", 5, 16, 7, 2, 90, 160),
    ("policy small layer1 3x3", 16, 16, 3, 1, 23, 40),
    ("policy small layer2 3x3", 32, 32, 3, 1, 12, 20),
    ("policy small layer4 3x3", 128, 128, 3, 1, 3, 5),
    ("attention small stem", 3, 16, 7, 2, 96, 224),
    ("policy paper stem", 3, 64, 7, 2, 180, 320),
    ("detector small stem (3 ch)", 3, 8, 3, 2, 192, 320),
    ("detector small stem (4 ch)", 4, 8, 3, 2, 192, 320),
];

fn time(&(name, i, o, k, s, h, w): &Shape, runs: usize) {
    let device = Device::default();
    let p = k / 2;
    let conv = Conv2dConfig::new([i, o], [k, k])
        .with_stride([s, s])
        .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
        .with_bias(false)
        .init(&device);
    let x = Tensor::<4>::random([1, i, h, w], Distribution::Normal(0.0, 1.0), &device);
    conv.forward(x.clone()).into_data();
    let t = Instant::now();
    for _ in 0..runs {
        conv.forward(x.clone()).into_data();
    }
    let ms = t.elapsed().as_secs_f64() * 1e3 / runs as f64;
    let (oh, ow) = ((h + 2 * p - k) / s + 1, (w + 2 * p - k) / s + 1);
    let gflop = (oh * ow * o * i * k * k * 2) as f64 / 1e9;
    let rate = gflop / (ms / 1e3);
    println!("{name:<28} {i:>3}->{o:<3} {k}x{k}/{s} {w:>3}x{h:<3} {ms:9.3} ms {rate:7.2} GFLOP/s");
}

/// The whole ResNet18 encoder of a model, as trained and folded.
fn encoder(name: &str, width: usize, (w, h): (usize, usize), runs: usize) {
    let device = Device::default();
    let x = Tensor::<4>::random([1, 3, h, w], Distribution::Normal(0.0, 1.0), &device);
    let mut net = ResNet::new(Depth::ResNet18, width, &device).valid();
    for form in ["as trained", "folded"] {
        if form == "folded" {
            net.fold();
        }
        let run = || {
            for f in net.forward(x.clone()) {
                f.into_data();
            }
        };
        run();
        let t = Instant::now();
        for _ in 0..runs {
            run();
        }
        let ms = t.elapsed().as_secs_f64() * 1e3 / runs as f64;
        println!("{name:<28} ResNet18 width {width:<3} {w:>3}x{h:<3} {form:<10} {ms:9.3} ms");
    }
}

/// Mean milliseconds of `runs` runs of `run` (its result read back), after one warm-up run.
fn mean_ms(run: &dyn Fn() -> Tensor<4>, runs: usize) -> f64 {
    run().into_data();
    let t = Instant::now();
    for _ in 0..runs {
        run().into_data();
    }
    t.elapsed().as_secs_f64() * 1e3 / runs as f64
}

/// A named way to compute the stem.
type Way<'a> = (&'static str, Box<dyn Fn() -> Tensor<4> + 'a>);

/// The small models' stem (3 -> 16, 7x7, stride 2, padding 3) three ways: as it is, with the
/// input widened to 5 channels (zeros), and as a space-to-depth input (2x2 blocks: 12 channels
/// at half size) through a 4x4 stride-1 convolution, the same arithmetic on burn's gemm path.
fn stem_ways((w, h): (usize, usize), runs: usize) {
    let device = Device::default();
    let x = Tensor::<4>::random([1, 3, h, w], Distribution::Normal(0.0, 1.0), &device);
    let stem = |i: usize, k: usize, s: usize, p: usize| {
        Conv2dConfig::new([i, 16], [k, k])
            .with_stride([s, s])
            .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
            .with_bias(false)
            .init(&device)
    };
    let (plain, wide, s2d) = (stem(3, 7, 2, 3), stem(5, 7, 2, 3), stem(12, 4, 1, 0));
    let zeros = Tensor::<4>::zeros([1, 2, h, w], &device);
    let (hs, ws) = (h.div_ceil(2) + 3, w.div_ceil(2) + 3);
    let ways: [Way; 3] = [
        ("as it is (3 ch)", Box::new(|| plain.forward(x.clone()))),
        (
            "input widened to 5 ch",
            Box::new(|| wide.forward(Tensor::cat(vec![x.clone(), zeros.clone()], 1))),
        ),
        (
            "space-to-depth 12 ch 4x4",
            Box::new(|| {
                let p = x.clone().pad(
                    [(3, 2 * hs - h - 3), (3, 2 * ws - w - 3)],
                    burn::tensor::ops::PadMode::Constant(0.0),
                );
                let p = p
                    .reshape([1, 3, hs, 2, ws, 2])
                    .permute([0, 1, 3, 5, 2, 4])
                    .reshape([1, 12, hs, ws]);
                s2d.forward(p)
            }),
        ),
    ];
    for (name, run) in &ways {
        let ms = mean_ms(run, runs);
        let dims = run().dims();
        println!("stem {w}x{h} {name:<26} {ms:9.3} ms  out {dims:?}");
    }
}

/// Convolutions on `gazeflow_nn::conv`'s path (input channels, output channels, input height,
/// width, kernel, stride, padding): the attention model's U-Net++ decoder (3x3 stride 1), the
/// detector's (tiny, 640x384) and the paper policy's (320x180) 1x1 and stride-2 layers, and the
/// rewritten stems (4x4 on the space-to-depth input of the policy's and the attention model's
/// 7x7, 2x2 on that of a 3x3 stride-2 stem).
const PATH: [(usize, usize, usize, usize, usize, usize, usize); 21] = [
    (80, 16, 48, 112, 3, 1, 1),
    (16, 16, 48, 112, 3, 1, 1),
    (48, 16, 48, 112, 3, 1, 1),
    (96, 32, 24, 56, 3, 1, 1),
    (32, 32, 24, 56, 3, 1, 1),
    (24, 8, 96, 224, 3, 1, 1),
    (8, 8, 96, 224, 3, 1, 1),
    (192, 64, 12, 28, 3, 1, 1),
    (4, 32, 384, 640, 3, 2, 1),
    (32, 64, 192, 320, 3, 2, 1),
    (64, 32, 96, 160, 1, 1, 0),
    (128, 64, 96, 160, 1, 1, 0),
    (256, 128, 48, 80, 1, 1, 0),
    (64, 128, 48, 80, 3, 2, 1),
    (64, 128, 45, 80, 3, 2, 1),
    (64, 128, 45, 80, 1, 2, 0),
    (256, 512, 12, 20, 3, 2, 1),
    (256, 512, 12, 20, 1, 2, 0),
    (12, 64, 93, 163, 4, 1, 0),
    (12, 16, 51, 115, 4, 1, 0),
    (16, 32, 193, 321, 2, 1, 0),
];

/// Each of [`PATH`] through burn's `conv2d` and through `gazeflow_nn::conv`, the two in turn
/// for `rounds` rounds of `runs` (a noisy machine moves both alike); the fastest round each.
fn path_shapes(runs: usize, rounds: usize) {
    let device = Device::flex();
    for (i, o, h, w, k, s, p) in PATH {
        let conv = Conv2dConfig::new([i, o], [k, k])
            .with_stride([s, s])
            .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
            .init(&device);
        let x = Tensor::<4>::random([1, i, h, w], Distribution::Normal(0.0, 1.0), &device);
        let [.., oh, ow] = conv.forward(x.clone()).dims();
        let gflop = (oh * ow * o * i * k * k * 2) as f64 / 1e9;
        let ways: [Way; 2] = [
            ("burn conv2d", Box::new(|| conv.forward(x.clone()))),
            (
                "gazeflow conv",
                Box::new(|| gazeflow_nn::conv::forward(&conv, x.clone(), Activation::Identity)),
            ),
        ];
        let mut best = [f64::INFINITY; 2];
        for _ in 0..rounds {
            for (b, (_, run)) in best.iter_mut().zip(&ways) {
                *b = b.min(mean_ms(run, runs));
            }
        }
        for ((name, _), ms) in ways.iter().zip(best) {
            let rate = gflop / (ms / 1e3);
            println!("{k}x{k}/{s} {i:>3}->{o:<3} {w:>3}x{h:<3} {name:<14} {ms:9.3} ms {rate:7.2} GFLOP/s");
        }
    }
}

/// Max pools of the models (channels, input height, width, kernel, stride, padding): the
/// ResNet stem's (policy paper, attention small), the detector tiny's downsampling and SPP.
const POOLS: [(usize, usize, usize, usize, usize, usize); 6] = [
    (64, 90, 160, 3, 2, 1),
    (16, 48, 112, 3, 2, 1),
    (64, 96, 160, 2, 2, 0),
    (256, 12, 20, 5, 1, 2),
    (256, 12, 20, 9, 1, 4),
    (256, 12, 20, 13, 1, 6),
];

/// Each of [`POOLS`] through burn's `MaxPool2d` and through `gazeflow_nn::pool`, in turn for
/// `rounds` rounds of `runs`; the fastest round each.
fn pools(runs: usize, rounds: usize) {
    use burn::nn::pool::MaxPool2dConfig;
    let device = Device::flex();
    for (c, h, w, k, s, p) in POOLS {
        let pool = MaxPool2dConfig::new([k, k])
            .with_strides([s, s])
            .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
            .init();
        let x = Tensor::<4>::random([1, c, h, w], Distribution::Normal(0.0, 1.0), &device);
        let ways: [Way; 2] = [
            ("burn max_pool2d", Box::new(|| pool.forward(x.clone()))),
            (
                "gazeflow pool",
                Box::new(|| gazeflow_nn::pool::max_pool(&pool, x.clone())),
            ),
        ];
        let mut best = [f64::INFINITY; 2];
        for _ in 0..rounds {
            for (b, (_, run)) in best.iter_mut().zip(&ways) {
                *b = b.min(mean_ms(run, runs));
            }
        }
        for ((name, _), ms) in ways.iter().zip(best) {
            println!("pool {k}x{k}/{s} {c:>3} ch {w:>3}x{h:<3} {name:<16} {ms:9.3} ms");
        }
    }
}

fn main() {
    // As every process that runs models (gazeflow_nn::alloc).
    gazeflow_nn::alloc::keep_freed_memory();
    if std::env::args().any(|a| a == "--pool") {
        pools(10, 5);
        return;
    }
    if std::env::args().any(|a| a == "--path") {
        path_shapes(10, 5);
        return;
    }
    println!(
        "{:<28} {:<7} {:<5} {:<7} {:>12} {:>15}",
        "layer", "ch", "k/s", "input", "time", "rate"
    );
    for shape in &SHAPES {
        time(shape, 30);
    }
    encoder("policy small encoder", 16, (160, 90), 30);
    encoder("attention small encoder", 16, (224, 96), 30);
    encoder("policy paper encoder", 64, (320, 180), 5);
    stem_ways((160, 90), 30);
    stem_ways((224, 96), 30);
}
