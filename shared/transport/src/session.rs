//! One process's handle on the transport: its iceoryx2 node and the graph's configuration.

use crate::error::{Cause, TransportError};
use crate::namespace::config_for;
use crate::options::{OverflowPolicy, ServiceOptions};
use crate::Ipc;
use iceoryx2::prelude::*;

/// Factory of an output's data service.
pub(crate) type DataFactory =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<Ipc, [u8], ()>;
/// Factory of an output's wake-up service.
pub(crate) type EventFactory = iceoryx2::service::port_factory::event::PortFactory<Ipc>;

/// The iceoryx2 node of one process, scoped to one graph namespace.
pub struct Session {
    pub(crate) node: Node<Ipc>,
    config: Config,
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session").finish_non_exhaustive()
    }
}

impl Session {
    /// Opens the transport for process `node_name` in graph `namespace`.
    ///
    /// Signal handling is left to the caller (the SDK), so SIGINT/SIGTERM reach its own handler.
    pub fn open(namespace: &str, node_name: &str) -> Result<Self, TransportError> {
        iceoryx2::prelude::set_log_level_from_env_or(LogLevel::Error);
        let config = config_for(namespace)?;
        let name = NodeName::new(node_name).map_err(|e| TransportError::Name {
            name: node_name.to_string(),
            source: Box::new(e),
        })?;
        let node = NodeBuilder::new()
            .name(&name)
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Ipc>()
            .map_err(|e| TransportError::Node {
                node: node_name.to_string(),
                source: Box::new(e),
            })?;
        restrict_shared_files(namespace);
        Ok(Self { node, config })
    }

    /// The iceoryx2 configuration (prefix) this session uses.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Opens or creates both services (data and wake-up) of one output.
    pub(crate) fn open_services(
        &self,
        service: &str,
        opts: &ServiceOptions,
    ) -> Result<(DataFactory, EventFactory), TransportError> {
        let name: ServiceName = service.try_into().map_err(|e| TransportError::Name {
            name: service.to_string(),
            source: Box::new(e),
        })?;
        let fail = |e: Cause| TransportError::Service {
            service: service.to_string(),
            source: e,
        };
        let data = self
            .node
            .service_builder(&name)
            .publish_subscribe::<[u8]>()
            .max_publishers(2)
            .max_subscribers(opts.max_readers.max(1))
            .subscriber_max_buffer_size(opts.max_queue.max(1))
            .history_size(0)
            .subscriber_max_borrowed_samples(crate::MAX_BORROWED)
            .enable_safe_overflow(opts.policy == OverflowPolicy::DropOldest)
            .open_or_create()
            .map_err(|e| fail(Box::new(e)))?;
        let event = self
            .node
            .service_builder(&name)
            .event()
            .max_notifiers(2)
            .max_listeners(opts.max_readers.max(1))
            .open_or_create()
            .map_err(|e| fail(Box::new(e)))?;
        Ok((data, event))
    }
}

/// iceoryx2 makes its per-prefix node-counter segment (`…node.<version>.global_mgmt`)
/// readable and writable by every user, and no setting changes that; the graph's files are
/// its user's alone, so it is narrowed to owner-only as soon as it exists.
fn restrict_shared_files(namespace: &str) {
    use std::os::unix::fs::PermissionsExt;
    for f in crate::cleanup::shm_files(namespace) {
        let global = f
            .file_name()
            .is_some_and(|n| n.to_string_lossy().ends_with("global_mgmt"));
        if global {
            let _ = std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600));
        }
    }
}
