//! Counting parameters the way papers and PyTorch's `parameters()` do: burn's `num_params`
//! also counts every batch norm's running mean and variance, which are statistics, not
//! parameters, so a count compared with a reference would be off by them.

use burn::module::{Module, ModuleVisitor, Param};
use burn::tensor::Tensor;

/// Trainable values of `module` (everything but batch norms' `running_mean`/`running_var`).
pub fn trainable_params<M: Module>(module: &M) -> usize {
    struct Count {
        path: Vec<String>,
        n: usize,
    }
    impl ModuleVisitor for Count {
        fn enter_module(&mut self, name: &str, _container: &str) {
            self.path.push(name.to_string());
        }
        fn exit_module(&mut self, _name: &str, _container: &str) {
            self.path.pop();
        }
        fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
            let stat = matches!(
                self.path.last().map(String::as_str),
                Some("running_mean" | "running_var")
            );
            if !stat {
                self.n += p.lazy_shape().num_elements();
            }
        }
    }
    let mut count = Count {
        path: Vec::new(),
        n: 0,
    };
    module.visit(&mut count);
    count.n
}

#[cfg(test)]
mod tests {
    use burn::module::Module;
    use burn::nn::conv::Conv2dConfig;
    use burn::nn::BatchNormConfig;
    use burn::tensor::Device;

    #[test]
    fn batch_norm_statistics_are_not_parameters() {
        let d = Device::flex();
        let bn = BatchNormConfig::new(16).init(&d);
        assert_eq!(
            bn.num_params(),
            64,
            "burn counts weight, bias, mean, variance"
        );
        assert_eq!(super::trainable_params(&bn), 32);
        let conv = Conv2dConfig::new([3, 8], [3, 3]).init(&d);
        assert_eq!(super::trainable_params(&conv), 3 * 8 * 9 + 8);
    }
}
