//! The attention model's task: the paper's recipe (Smooth L1, AdamW) over maps of recorded
//! gaze, KLD/CC/NSS/SIM held out, `best.bpk` by the highest held-out CC.

use super::{ModelTask, Trains};
use crate::fit::Task;
use crate::report::Epoch;
use crate::LearnError;
use gazeflow_attention::train::{EpochReport, Example, Trainer};
use gazeflow_attention::{checkpoint, AttentionModel, ModelConfig};
use std::path::Path;

/// An attention run on its examples.
pub type AttentionTask<'a> = ModelTask<'a, Trainer>;

impl Trains for Trainer {
    type Config = ModelConfig;
    type Example = Example;

    fn steps(&self, n: usize) -> usize {
        self.total_steps(n)
    }

    fn save_weights(m: &AttentionModel, cfg: &ModelConfig, path: &Path) -> Result<(), LearnError> {
        Ok(checkpoint::save(m, cfg, path)?)
    }
}

impl Task for AttentionTask<'_> {
    type Row = EpochReport;
    const LOSS_DIGITS: usize = 5;

    fn epoch(
        &mut self,
        each_step: &mut dyn FnMut(usize, usize, f64),
    ) -> Result<EpochReport, LearnError> {
        Ok(self.trainer.epoch(self.train, self.val, each_step))
    }

    fn line(e: &Epoch<EpochReport>) -> String {
        format!(
            "epoch {:>3}  train loss {:.5}  val loss {:.5}  CC {:.3}  NSS {:.3}  KLD {:.3}  SIM {:.3}  {:.1} examples/s  lr {:.2e}",
            e.epoch, e.train_loss, e.val.loss, e.val.cc, e.val.nss, e.val.kld, e.val.sim, e.examples_per_s, e.lr
        )
    }

    fn better(new: &EpochReport, best: &EpochReport) -> bool {
        new.val.cc > best.val.cc
    }
}
