//! ROS 1 bridge: the graph's drive commands on the car's ROS stack, as
//! `ackermann_msgs/AckermannDriveStamped`.
// Without the `ros` feature only the params are checked: the pacing is then unused.
#![cfg_attr(not(feature = "ros"), allow(dead_code))]

mod pacer;
#[cfg(feature = "ros")]
mod publish;

use anyhow::Result;
use gazeflow_node::Node;
use serde::Deserialize;

/// The node's params (see node.yaml for what each means).
#[derive(Debug, Deserialize)]
pub struct Params {
    master_uri: String,
    topic: String,
    ros_node_name: String,
    frame_id: String,
    max_rate_hz: f64,
    stale_ms: f64,
}

fn main() -> Result<()> {
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let p: Params = node.params()?;
    let pacer = pacer::Pacer::new(p.max_rate_hz, p.stale_ms)?;
    #[cfg(feature = "ros")]
    return publish::run(&mut node, &p, pacer);
    #[cfg(not(feature = "ros"))]
    {
        let _ = (&mut node, pacer);
        anyhow::bail!(
            "this ros1-bridge was built without ROS: export GAZEFLOW_FEATURES=ros1-bridge/ros and \
             build the launcher with --features $GAZEFLOW_FEATURES (needs libssl-dev, pkg-config)"
        )
    }
}
