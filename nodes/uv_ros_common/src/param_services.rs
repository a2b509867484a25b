//! The six rcl_interfaces parameter services (`~/get_parameters`, `~/get_parameter_types`,
//! `~/set_parameters`, `~/set_parameters_atomically`, `~/list_parameters`,
//! `~/describe_parameters`) in the node's own service mapping, so that `ros2 param` works
//! from rmw_cyclonedds_cpp as from rmw_fastrtps_cpp.
//!
//! ros2-client's Spinner serves them in one fixed mapping (`Enhanced`, the Fast DDS form:
//! node.rs, "TODO: parameterize"), which Cyclone clients cannot call. With `service_mapping:
//! auto` (the default) or `cyclone`, the node starts without the Spinner's parameter servers
//! and these [`AutoServer`](crate::service::AutoServer)s answer both forms instead, on a
//! thread of their own. The answers come from ros2-client's `ParameterServiceHandle`
//! (patches/ros2-client-0.12.1-parameter-service-handle.patch): the same store, validator,
//! set action and `/parameter_events` as the Spinner's servers, so only the wire form
//! differs. With `enhanced` or `basic` the Spinner serves them as before.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use ros2_client::dds::rustdds::{DomainParticipant, QosPolicies, GUID};
use ros2_client::dds::{Node, ParameterServiceHandle};
use ros2_client::rcl_interfaces as rcl;

use crate::error::RosError;
use crate::node::{list_as_own, Waiter};
use crate::service::{auto_server, ServiceServer};

/// The parameter services' thread; stopped and joined on drop.
#[derive(Debug)]
pub(crate) struct ParameterServices {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// One parameter service: its server, typed.
type Served<Req, Resp> = ServiceServer<Req, Resp>;

/// Every server of the six, by request and response type.
struct Servers {
    get: Served<rcl::GetParametersRequest, rcl::GetParametersResponse>,
    get_types: Served<rcl::GetParameterTypesRequest, rcl::GetParameterTypesResponse>,
    set: Served<rcl::SetParametersRequest, rcl::SetParametersResponse>,
    set_atomically: Served<rcl::SetParametersRequest, rcl::SetParametersAtomicallyResponse>,
    list: Served<rcl::ListParametersRequest, rcl::ListParametersResponse>,
    describe: Served<rcl::DescribeParametersRequest, rcl::DescribeParametersResponse>,
}

impl Servers {
    fn create(
        participant: &DomainParticipant,
        node: &str,
        qos: &QosPolicies,
    ) -> Result<Servers, RosError> {
        let server = |service: &str, type_name: &str| {
            auto_server(
                participant,
                &format!("{node}/{service}"),
                "rcl_interfaces",
                type_name,
                qos,
            )
        };
        Ok(Servers {
            get: ServiceServer::Auto(server("get_parameters", "GetParameters")?),
            get_types: ServiceServer::Auto(server("get_parameter_types", "GetParameterTypes")?),
            set: ServiceServer::Auto(server("set_parameters", "SetParameters")?),
            set_atomically: ServiceServer::Auto(server(
                "set_parameters_atomically",
                "SetParametersAtomically",
            )?),
            list: ServiceServer::Auto(server("list_parameters", "ListParameters")?),
            describe: ServiceServer::Auto(server("describe_parameters", "DescribeParameters")?),
        })
    }

    /// The request reader and reply writer of every server (to list them as the node's).
    fn endpoints(&self) -> Vec<(GUID, GUID)> {
        [
            self.get.endpoints(),
            self.get_types.endpoints(),
            self.set.endpoints(),
            self.set_atomically.endpoints(),
            self.list.endpoints(),
            self.describe.endpoints(),
        ]
        .into_iter()
        .flatten()
        .collect()
    }

    fn register(&mut self, waiter: &mut Waiter) -> Result<(), RosError> {
        waiter.register(&mut self.get)?;
        waiter.register(&mut self.get_types)?;
        waiter.register(&mut self.set)?;
        waiter.register(&mut self.set_atomically)?;
        waiter.register(&mut self.list)?;
        waiter.register(&mut self.describe)
    }

    /// Answers every waiting request.
    fn answer(&self, h: &ParameterServiceHandle) {
        self.get
            .answer_pending("get_parameters", |r| h.get_parameters(&r));
        self.get_types
            .answer_pending("get_parameter_types", |r| h.get_parameter_types(&r));
        self.set
            .answer_pending("set_parameters", |r| h.set_parameters(&r));
        self.set_atomically
            .answer_pending("set_parameters_atomically", |r| {
                h.set_parameters_atomically(&r)
            });
        self.list
            .answer_pending("list_parameters", |r| h.list_parameters(&r));
        self.describe
            .answer_pending("describe_parameters", |r| h.describe_parameters(&r));
    }
}

impl ParameterServices {
    /// Creates the six servers of `node` on `participant`, lists their endpoints as the
    /// node's (so that `ros2 node info` shows them) and answers them from the node's
    /// [`ParameterServiceHandle`] on a thread of their own.
    pub(crate) fn start(
        participant: &DomainParticipant,
        node: &mut Node,
        qos: &QosPolicies,
    ) -> Result<ParameterServices, RosError> {
        let mut servers = Servers::create(participant, &node.fully_qualified_name(), qos)?;
        for endpoints in servers.endpoints() {
            list_as_own(node, endpoints);
        }
        let handle = node.parameter_service_handle();
        // 100 ms: the stop flag is seen at least that often
        let mut waiter = Waiter::new(Duration::from_millis(100))?;
        servers.register(&mut waiter)?;
        let stop = Arc::new(AtomicBool::new(false));
        let stop_seen = Arc::clone(&stop);
        let thread = std::thread::Builder::new()
            .name("parameter-services".into())
            .spawn(move || {
                while !stop_seen.load(Ordering::Relaxed) {
                    servers.answer(&handle);
                    waiter.wait();
                }
            })
            .map_err(|e| RosError::dds("start the parameter services' thread", e))?;
        Ok(ParameterServices {
            stop,
            thread: Some(thread),
        })
    }
}

impl Drop for ParameterServices {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            if thread.join().is_err() {
                log::error!("the parameter services' thread panicked");
            }
        }
    }
}
