//! The closed sets of the command line (devices, presets, scales, regimes) as clap
//! `ValueEnum`s: a wrong name fails while parsing, with the names it could have been, and
//! `--help` lists them. The libraries below take the names ([`Backend::name`] and so on), so
//! none of them depends on clap, and the names in run folders and cells stay what they were.

/// A closed set: a `ValueEnum` whose variants are named as on the command line (with the
/// aliases each accepts), and `name()` giving that name back for the libraries and files.
macro_rules! closed_set {
    ($(#[$meta:meta])* $set:ident {
        $($(#[$vmeta:meta])* $variant:ident = $text:literal $(| $alias:literal)*,)+
    }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
        pub enum $set {
            $($(#[$vmeta])* #[value(name = $text $(, alias = $alias)*)] $variant,)+
        }

        impl $set {
            /// The name on the command line, in reports and in the libraries that take it.
            pub fn name(self) -> &'static str {
                match self {
                    $(Self::$variant => $text,)+
                }
            }
        }

        impl std::fmt::Display for $set {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

closed_set! {
    /// The burn device a model runs on (`gazeflow_nn::backend::device` takes the name).
    Backend {
        /// The CPU, always built.
        Flex = "flex" | "cpu",
        /// The GPU (Vulkan, Metal or DX12); needs the `wgpu` feature.
        Wgpu = "wgpu" | "gpu",
    }
}

closed_set! {
    /// The attention model's configurations (`AttentionConfig::preset`).
    AttentionPreset {
        /// The CPU model (the shipped one).
        Small = "small",
        /// U-Net++ on a ResNet18 encoder.
        Resnet18 = "resnet18",
        /// U-Net++ on a ResNet34 encoder: the paper's.
        Resnet34 = "resnet34" | "paper",
    }
}

closed_set! {
    /// The detector's configurations (`DetectorConfig::preset`).
    DetectorPreset {
        /// The CPU model at 320x192.
        Small = "small",
        /// YOLOv7-tiny at 640x384: the paper-scale model.
        Tiny = "tiny",
    }
}

closed_set! {
    /// The imitation policy's configurations (`PolicyConfig::preset`).
    PolicyPreset {
        /// ResNet18 at quarter width, 160x90 (CPU).
        Small = "small",
        /// ResNet18 at 320x180: the paper's.
        Paper = "paper",
    }
}

closed_set! {
    /// How large an experiment runs (each experiment's `scale.rs` says what each means).
    Scale {
        /// Minutes, every file, no result.
        Ci = "ci",
        /// The first 2-core scale.
        Cpu = "cpu",
        /// The second 2-core scale: more seeds, the new arms.
        Cpu2 = "cpu2",
        /// The paper's models and data sizes: a GPU.
        Paper = "paper",
    }
}

closed_set! {
    /// What the brightness experiment's detectors train under.
    Regime {
        /// The paper's: YOLOv7's HSV value gain (brightness x0.6 to x1.4) and the simulator's
        /// per-drive lighting (+-15 %), so 75-125 % lie inside the training distribution.
        Paper = "paper",
        /// Out of distribution: the value gain off and one lighting for every drive, so every
        /// factor but 100 % is a brightness no detector saw.
        Ood = "ood",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    /// Every name and alias parses back to its variant, and `name()` is the variant's clap
    /// name, so what a file records is what the command line accepts.
    fn round_trips<T: ValueEnum + PartialEq + std::fmt::Debug + Copy>(name: fn(T) -> &'static str) {
        for v in T::value_variants() {
            let pv = v.to_possible_value().expect("no hidden variants");
            assert_eq!(pv.get_name(), name(*v));
            for alias in pv.get_name_and_aliases() {
                assert_eq!(T::from_str(alias, false).ok(), Some(*v), "{alias}");
            }
        }
    }

    #[test]
    fn names_and_aliases_round_trip() {
        round_trips(Backend::name);
        round_trips(AttentionPreset::name);
        round_trips(DetectorPreset::name);
        round_trips(PolicyPreset::name);
        round_trips(Scale::name);
        round_trips(Regime::name);
        assert_eq!(Backend::from_str("gpu", false), Ok(Backend::Wgpu));
        assert!(Backend::from_str("tpu", false).is_err());
    }

    #[test]
    fn every_preset_name_is_one_the_library_knows() {
        for p in AttentionPreset::value_variants() {
            assert!(
                gazeflow_attention::ModelConfig::preset(p.name()).is_some(),
                "{p}"
            );
        }
        for p in DetectorPreset::value_variants() {
            assert!(
                gazeflow_detect::DetectorConfig::preset(p.name(), 3, 2).is_some(),
                "{p}"
            );
        }
        let marks = gazeflow_policy::MarkSource::None;
        for p in PolicyPreset::value_variants() {
            assert!(
                gazeflow_policy::PolicyConfig::preset(p.name(), marks).is_some(),
                "{p}"
            );
        }
        for b in Backend::value_variants() {
            let e = gazeflow_nn::backend::device(b.name()).err();
            assert!(
                !matches!(e, Some(gazeflow_nn::backend::BackendError::Unknown(_))),
                "{b}"
            );
        }
    }
}
