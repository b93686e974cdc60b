//! The imitation policy's task: AdamW epochs over its examples, the held-out MSE per output,
//! `best.bpk` by the lowest held-out MSE.

use super::{ModelTask, Trains};
use crate::fit::Task;
use crate::policy_report::EpochRow;
use crate::report::Epoch;
use crate::LearnError;
use gazeflow_policy::config::PolicyConfig;
use gazeflow_policy::examples::Example;
use gazeflow_policy::train::Trainer;
use gazeflow_policy::{checkpoint, PolicyModel};
use std::path::Path;

/// A policy run on its examples.
pub type PolicyTask<'a> = ModelTask<'a, Trainer>;

impl Trains for Trainer {
    type Config = PolicyConfig;
    type Example = Example;

    fn steps(&self, n: usize) -> usize {
        self.total_steps(n)
    }

    fn save_weights(m: &PolicyModel, cfg: &PolicyConfig, path: &Path) -> Result<(), LearnError> {
        Ok(checkpoint::save(m, cfg, path)?)
    }
}

impl Task for PolicyTask<'_> {
    type Row = EpochRow;

    fn epoch(
        &mut self,
        each_step: &mut dyn FnMut(usize, usize, f64),
    ) -> Result<EpochRow, LearnError> {
        let r = self.trainer.epoch(self.train, self.val, each_step);
        Ok(EpochRow {
            loss: r.train_loss,
            lr: r.lr,
            val: r.val,
            examples_per_s: r.examples_per_s,
        })
    }

    fn line(row: &Epoch<EpochRow>) -> String {
        format!(
            "epoch {:>3}  loss {:.4}  held out MSE {:.4} (steering {:.5} rad², speed {:.4} (m/s)²)  {:.0} examples/s  lr {:.2e}",
            row.epoch, row.loss, row.val.mse, row.val.steering_mse, row.val.speed_mse,
            row.examples_per_s, row.lr
        )
    }

    fn better(new: &EpochRow, best: &EpochRow) -> bool {
        new.val.mse < best.val.mse
    }
}
