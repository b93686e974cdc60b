//! The attention model's task: the paper's recipe (Smooth L1, AdamW) over maps of recorded
//! gaze, KLD/CC/NSS/SIM held out, `best.bpk` by the highest held-out CC.

use crate::fit::{Progress, Task};
use crate::run::RunFolder;
use crate::LearnError;
use gazeflow_attention::checkpoint;
use gazeflow_attention::train::{EpochReport, Example, Trainer};
use gazeflow_attention::ModelConfig;
use gazeflow_nn::optimise::ModelTrainer;

/// An attention run on its examples.
pub struct AttentionTask<'a> {
    /// The run's trainer.
    pub trainer: Trainer,
    /// The model's configuration (saved beside its weights).
    pub cfg: ModelConfig,
    /// Training examples.
    pub train: &'a [Example],
    /// Held-out examples.
    pub val: &'a [Example],
}

impl Task for AttentionTask<'_> {
    type Row = EpochReport;
    const LOSS_DIGITS: usize = 5;

    fn progress(&self) -> Progress {
        self.trainer.progress()
    }

    fn total_steps(&self) -> usize {
        self.trainer.total_steps(self.train.len())
    }

    fn epoch(
        &mut self,
        each_step: &mut dyn FnMut(usize, usize, f64),
    ) -> Result<EpochReport, LearnError> {
        Ok(self.trainer.epoch(self.train, self.val, each_step))
    }

    fn line(e: &EpochReport) -> String {
        format!(
            "epoch {:>3}  train loss {:.5}  val loss {:.5}  CC {:.3}  NSS {:.3}  KLD {:.3}  SIM {:.3}  {:.1} examples/s  lr {:.2e}",
            e.epoch, e.train_loss, e.val.loss, e.val.cc, e.val.nss, e.val.kld, e.val.sim, e.examples_per_s, e.lr
        )
    }

    fn better(new: &EpochReport, best: &EpochReport) -> bool {
        new.val.cc > best.val.cc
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
