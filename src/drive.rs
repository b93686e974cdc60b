//! `gazeflow sim record`: a simulated drive into an MCAP file (written by `gazeflow-simrec`).

use crate::cli::SimRecordArgs;
use anyhow::Result;
use gazeflow_simrec::DriveOptions;

/// Runs the command.
pub fn record(args: &SimRecordArgs) -> Result<i32> {
    println!("{}", gazeflow_simrec::write_drive(&args.options()?)?);
    Ok(0)
}

impl SimRecordArgs {
    /// The drive these arguments describe.
    pub fn options(&self) -> Result<DriveOptions> {
        Ok(DriveOptions {
            out: self.out.clone(),
            frames: self.frames,
            seed: self.seed,
            compression: self.compression,
            no_scene: self.no_scene,
            boxes: self.boxes,
            cars: self.cars,
            epoch_ns: self.epoch_ns,
            node: self.node.clone(),
            fixed_lighting: self.fixed_lighting,
            gaze_seed: self.gaze_seed,
        })
    }
}
