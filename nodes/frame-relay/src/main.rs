//! Frame relay: each frame in, the same frame out, with the source frame's lineage, so a sink
//! after it checks content by `source_sequence` and latency from the original capture.

use anyhow::Result;
use gazeflow_node::{Event, Node};

fn main() -> Result<()> {
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let mut out = node.take_output("frame")?;
    while let Some(event) = node.recv()? {
        let Event::Input(msg) = event else { continue };
        let payload = msg.payload();
        out.send(payload, msg.lineage())?;
    }
    Ok(())
}
