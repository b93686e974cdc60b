//! The imitation policy's task: AdamW epochs over its examples, the held-out MSE per output,
//! `best.bpk` by the lowest held-out MSE.

use crate::fit::{Progress, Task};
use crate::policy_report::EpochRow;
use crate::run::RunFolder;
use crate::LearnError;
use gazeflow_nn::optimise::ModelTrainer;
use gazeflow_policy::checkpoint;
use gazeflow_policy::config::PolicyConfig;
use gazeflow_policy::examples::Example;
use gazeflow_policy::train::Trainer;

/// A policy run on its examples.
pub struct PolicyTask<'a> {
    /// The run's trainer.
    pub trainer: Trainer,
    /// The model's configuration (saved beside its weights).
    pub cfg: PolicyConfig,
    /// Training examples.
    pub train: &'a [Example],
    /// Held-out examples.
    pub val: &'a [Example],
}

impl Task for PolicyTask<'_> {
    type Row = EpochRow;

    fn progress(&self) -> Progress {
        self.trainer.progress()
    }

    fn total_steps(&self) -> usize {
        self.trainer.total_steps(self.train.len())
    }

    fn epoch(
        &mut self,
        each_step: &mut dyn FnMut(usize, usize, f64),
    ) -> Result<EpochRow, LearnError> {
        let r = self.trainer.epoch(self.train, self.val, each_step);
        Ok(EpochRow {
            epoch: r.epoch,
            loss: r.train_loss,
            lr: r.lr,
            val: r.val,
            examples_per_s: r.examples_per_s,
        })
    }

    fn line(row: &EpochRow) -> String {
        format!(
            "epoch {:>3}  loss {:.4}  held out MSE {:.4} (steering {:.5} rad², speed {:.4} (m/s)²)  {:.0} examples/s  lr {:.2e}",
            row.epoch, row.loss, row.val.mse, row.val.steering_mse, row.val.speed_mse,
            row.examples_per_s, row.lr
        )
    }

    fn better(new: &EpochRow, best: &EpochRow) -> bool {
        new.val.mse < best.val.mse
    }

    fn save(&self, files: &RunFolder) -> Result<(), LearnError> {
        checkpoint::save(&self.trainer.model(), &self.cfg, &files.last())?;
        Ok(self.trainer.save_optimizer(&files.optimizer())?)
    }

    fn save_best(&self, files: &RunFolder) -> Result<(), LearnError> {
        Ok(checkpoint::save(
            &self.trainer.model(),
            &self.cfg,
            &files.best(),
        )?)
    }
}
