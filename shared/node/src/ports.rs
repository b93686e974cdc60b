//! Opening a node's ports: its outputs as publishers, its inputs as subscribers or timers,
//! each with its counters, and joining the launcher (which attaches the inputs once every node
//! has created its ports).

use crate::control::{self, ClosedFlags};
use crate::error::NodeError;
use crate::input::{Feed, Input};
use crate::output::Output;
use crate::stats::{InputCounters, OutputCounters};
use gazeflow_graph::runtime::{InputConfig, NodeConfig, ServiceSettings};
use gazeflow_graph::spec::{QueuePolicy, Source};
use gazeflow_msg::MessageKind;
use gazeflow_transport::{OverflowPolicy, ServiceOptions, Session};
use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

fn service_options(s: &ServiceSettings) -> ServiceOptions {
    ServiceOptions {
        max_queue: s.max_queue,
        max_readers: s.max_readers,
        policy: if s.block {
            OverflowPolicy::Block
        } else {
            OverflowPolicy::DropOldest
        },
    }
}

pub(crate) fn kind_of(name: &str) -> Result<MessageKind, NodeError> {
    Ok(name.parse::<MessageKind>()?)
}

/// The output ports of `config`, with their counters.
#[allow(clippy::type_complexity)]
pub(crate) fn open_outputs(
    session: &Session,
    config: &NodeConfig,
) -> Result<
    (
        BTreeMap<String, Output>,
        BTreeMap<String, Arc<OutputCounters>>,
    ),
    NodeError,
> {
    let mut outputs = BTreeMap::new();
    let mut counters_by_name = BTreeMap::new();
    for (name, out) in &config.outputs {
        let counters = Arc::new(OutputCounters::default());
        let publisher =
            session.publisher(&out.service, &service_options(&out.service_settings), 4096)?;
        tracing::debug!("output `{name}` ({}) on service {}", out.kind, out.service);
        counters_by_name.insert(name.clone(), counters.clone());
        outputs.insert(
            name.clone(),
            Output::new(
                name.clone(),
                kind_of(&out.kind)?,
                config.node_id.clone(),
                publisher,
                counters,
            ),
        );
    }
    Ok((outputs, counters_by_name))
}

/// The input ports of `config`, with their counters and "upstream finished" flags.
#[allow(clippy::type_complexity)]
pub(crate) fn open_inputs(
    session: &Session,
    config: &NodeConfig,
) -> Result<
    (
        Vec<Input>,
        BTreeMap<String, Arc<InputCounters>>,
        ClosedFlags,
    ),
    NodeError,
> {
    let mut inputs = Vec::new();
    let mut counters_by_name = BTreeMap::new();
    let mut closed_flags = BTreeMap::new();
    for (name, input) in &config.inputs {
        let counters = Arc::new(InputCounters::default());
        counters_by_name.insert(name.clone(), counters.clone());
        let feed = input_feed(session, name, input, &mut closed_flags)?;
        let source_node = match &input.source {
            Source::Node { node, .. } => Some(node.as_str()),
            Source::Timer { .. } => None,
        };
        inputs.push(Input::new(
            name,
            kind_of(&input.kind)?,
            feed,
            counters,
            source_node,
        ));
    }
    Ok((inputs, counters_by_name, closed_flags))
}

/// Where input `name` reads from: a timer, or a shared-memory subscriber (whose "closed" flag
/// goes into `closed_flags`).
fn input_feed(
    session: &Session,
    name: &str,
    input: &InputConfig,
    closed_flags: &mut ClosedFlags,
) -> Result<Feed, NodeError> {
    match (&input.source, &input.service) {
        (Source::Timer { period_ns }, _) => {
            let period = Duration::from_nanos((*period_ns).max(1));
            Ok(Feed::Timer {
                period,
                next: Instant::now() + period,
            })
        }
        (Source::Node { .. }, Some(service)) => {
            let mut opts = service_options(&input.service_settings);
            opts.policy = match input.policy {
                QueuePolicy::Block => OverflowPolicy::Block,
                QueuePolicy::DropOldest if input.service_settings.block => OverflowPolicy::Block,
                QueuePolicy::DropOldest => OverflowPolicy::DropOldest,
            };
            let sub = session.subscriber(service, &opts, input.queue_size)?;
            let closed = Arc::new(AtomicBool::new(false));
            closed_flags.insert(name.to_string(), closed.clone());
            Ok(Feed::Shm {
                sub: Box::new(sub),
                last_sequence: Default::default(),
                closed,
                closed_reported: false,
            })
        }
        (Source::Node { .. }, None) => {
            Err(NodeError::Config(format!("input `{name}` has no service")))
        }
    }
}

/// Says hello to the launcher at `socket`, attaches the inputs when it says `connect`, and
/// waits for `go`; the reporter keeps the counters flowing to it.
#[allow(clippy::type_complexity)]
pub(crate) fn join_launcher(
    socket: &std::path::Path,
    node_id: &str,
    inputs: &[Input],
    counters: (
        BTreeMap<String, Arc<OutputCounters>>,
        BTreeMap<String, Arc<InputCounters>>,
    ),
    closed_flags: ClosedFlags,
) -> Result<Option<Arc<control::Reporter>>, NodeError> {
    let attach = || {
        for input in inputs {
            if let Feed::Shm { sub, .. } = &input.feed {
                if let Err(e) = sub.connect() {
                    tracing::warn!("input `{}`: {e}", input.name);
                }
            }
        }
    };
    control::join(
        socket,
        node_id,
        counters.0,
        counters.1,
        closed_flags,
        &attach,
    )
}
