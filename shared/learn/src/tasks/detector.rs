//! The detector's task: the paper's recipe over augmented samples, COCO mAP of the averaged
//! weights held out, `best.bpk` by the highest mAP@.5:.95. `last.bpk` and `best.bpk` hold the
//! averaged weights (what is evaluated and shipped), `raw.bpk` the raw ones a resumed run needs.

use crate::detector_report::EpochRow;
use crate::detector_run::{score, steps_per_epoch, train_epoch, RunParams};
use crate::fit::{Progress, RunState, Task};
use crate::report::Epoch;
use crate::run::RunFolder;
use crate::LearnError;
use gazeflow_detect::augment::Sample;
use gazeflow_detect::checkpoint;
use gazeflow_detect::train::{learning_rate, Trainer};
use gazeflow_detect::DetectorConfig;
use gazeflow_nn::optimise::ModelTrainer;
use gazeflow_nn::Device;
use std::time::Instant;

/// A detector run on its samples.
pub struct DetectorTask<'a> {
    /// The run's trainer.
    pub trainer: Trainer,
    /// The model's configuration (saved beside its weights).
    pub cfg: DetectorConfig,
    /// How the run trains.
    pub run: RunParams,
    /// The device batches are made on.
    pub device: Device,
    /// Training samples.
    pub train: &'a [Sample],
    /// Held-out samples.
    pub val: &'a [Sample],
}

impl RunState for DetectorTask<'_> {
    fn progress(&self) -> Progress {
        self.trainer.progress()
    }

    fn total_steps(&self) -> usize {
        steps_per_epoch(self.train.len(), self.run.batch) * self.run.epochs
    }

    fn save(&self, files: &RunFolder) -> Result<(), LearnError> {
        checkpoint::save(self.trainer.ema(), &self.cfg, &files.last())?;
        checkpoint::save(&self.trainer.model(), &self.cfg, &files.raw())?;
        Ok(self.trainer.save_optimizer(&files.optimizer())?)
    }

    fn save_best(&self, files: &RunFolder) -> Result<(), LearnError> {
        Ok(checkpoint::save(
            self.trainer.ema(),
            &self.cfg,
            &files.best(),
        )?)
    }
}

impl Task for DetectorTask<'_> {
    type Row = EpochRow;

    fn epoch(
        &mut self,
        each_step: &mut dyn FnMut(usize, usize, f64),
    ) -> Result<EpochRow, LearnError> {
        let started = Instant::now();
        let (run, cfg) = (&self.run, &self.cfg);
        let loss = train_epoch(
            &mut self.trainer,
            self.train,
            cfg,
            run,
            &self.device,
            each_step,
        );
        let spe = steps_per_epoch(self.train.len(), run.batch);
        let progress = self.trainer.progress();
        Ok(EpochRow {
            loss,
            lr: learning_rate(
                &run.recipe,
                progress.step.saturating_sub(1),
                spe,
                run.epochs,
            ),
            samples_per_s: self.train.len() as f64 / started.elapsed().as_secs_f64().max(1e-9),
            val: score(self.trainer.ema(), cfg, self.val, run.batch, &self.device)?,
        })
    }

    fn line(row: &Epoch<EpochRow>) -> String {
        format!(
            "epoch {:>3}  loss {:.4} (box {:.4}, obj {:.4}, cls {:.4})  val mAP@.5 {:.3}  mAP@.5:.95 {:.3}  {:.1} samples/s  lr {:.2e}",
            row.epoch, row.loss.total, row.loss.boxes, row.loss.objectness, row.loss.classes,
            row.val.map50, row.val.map50_95, row.samples_per_s, row.lr
        )
    }

    fn better(new: &EpochRow, best: &EpochRow) -> bool {
        new.val.map50_95 > best.val.map50_95
    }
}
