//! Node set-up shared by the four nodes: logging, signals, the DDS participant (domain id
//! and discovery range from the environment), name resolution with remapping, QoS
//! profiles, service mapping, the ROS 2 parameter services, and a poll loop that ends on
//! SIGINT/SIGTERM.
//!
//! Parameter services: every node offers the six `rcl_interfaces` services
//! (`~/list_parameters`, `~/get_parameters`, `~/get_parameter_types`, `~/describe_parameters`,
//! `~/set_parameters`, `~/set_parameters_atomically`) with the values it took at start-up
//! ([`crate::params::Declared`]), so `ros2 param list / get / describe / set` work as on any
//! ROS 2 node. Under `service_mapping: auto` (the default) and `cyclone` the node serves them
//! on a thread of its own in both wire forms (`crate::param_services`), so rmw_fastrtps_cpp
//! and rmw_cyclonedds_cpp clients alike get answers; under `enhanced` and `basic`
//! ros2-client's `Spinner` serves them, in rmw_fastrtps_cpp's form only. Either way the
//! answers come from ros2-client's parameter store: a `set` is checked by the node's
//! run-time rules (refused with the reason for a parameter read at start-up), applied by the
//! node's loop from [`RosNode::parameter_changes`] and announced on `/parameter_events`.

use std::net::{IpAddr, Ipv4Addr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::dds::rustdds::{DomainParticipantBuilder, QosPolicies, GUID};
use ros2_client::gid::Gid;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{
    Client, Context, MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue, Publisher,
    QosProfile, ServiceTypeName, Subscription,
};
use uv_print_msgs::{RosMessage, RosService};

use crate::args::RosArgs;
use crate::error::RosError;
use crate::params::{Declared, Params};
use crate::service::{Mapping, ServiceServer};

/// `ROS_AUTOMATIC_DISCOVERY_RANGE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Only this host: every DDS packet stays on loopback.
    Localhost,
    /// The local subnet (the ROS 2 default).
    Subnet,
}

impl DiscoveryRange {
    /// From the environment variable's value (unset or empty = SUBNET, as in ROS 2).
    pub fn from_env_value(value: Option<&str>) -> Result<DiscoveryRange, RosError> {
        match value.map(str::trim) {
            None | Some("") | Some("SUBNET") | Some("SYSTEM_DEFAULT") => Ok(DiscoveryRange::Subnet),
            Some("LOCALHOST") => Ok(DiscoveryRange::Localhost),
            Some(other) => Err(RosError::Env {
                var: "ROS_AUTOMATIC_DISCOVERY_RANGE",
                value: other.to_owned(),
                why: "expected LOCALHOST or SUBNET (OFF is not supported)".into(),
            }),
        }
    }
}

/// `ROS_DOMAIN_ID` (unset or empty = 0; 0..=232 as in ROS 2).
pub fn domain_id_from_env(value: Option<&str>) -> Result<u16, RosError> {
    match value.map(str::trim) {
        None | Some("") => Ok(0),
        Some(v) => v
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| RosError::Env {
                var: "ROS_DOMAIN_ID",
                value: v.to_owned(),
                why: "expected an integer 0..=232".into(),
            }),
    }
}

/// `service_mapping` parameter: `auto` (rmw_cyclonedds_cpp and rmw_fastrtps_cpp clients
/// at once, default), `cyclone` (rmw_cyclonedds_cpp), `enhanced` (rmw_fastrtps_cpp /
/// Connext extended), `basic`. See [`crate::service`].
pub fn parse_service_mapping(text: &str) -> Result<Mapping, String> {
    Mapping::parse(text)
}

/// Reliable, transient local, keep last 1: late joiners get the last sample (latched).
pub fn qos_latched() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// Reliable, volatile, keep last 10 (rclcpp's default).
pub fn qos_default() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// rmw's services default: reliable, volatile, keep last 10.
pub fn qos_services() -> QosProfile {
    qos_default()
}

/// Installs the logger: `--log-level` wins, then `RUST_LOG`, then info (DDS internals warn).
pub fn init_logging(level: Option<log::LevelFilter>) {
    let mut b = env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or("info,rustdds=error,ros2_client=warn"),
    );
    if let Some(level) = level {
        b.filter_level(level)
            .filter_module("rustdds", level.min(log::LevelFilter::Error));
    }
    b.format_timestamp_millis();
    // a second init (tests) keeps the first logger
    let _ = b.try_init();
}

/// Set on SIGINT / SIGTERM.
pub fn shutdown_flag() -> Result<Arc<AtomicBool>, RosError> {
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&flag))
            .map_err(|e| RosError::dds("install the signal handler", e))?;
    }
    Ok(flag)
}

/// Common parameters every node takes.
#[derive(Debug, Clone, Copy)]
pub struct CommonParams {
    /// Wire mapping of services.
    pub service_mapping: Mapping,
}

impl CommonParams {
    /// Takes `service_mapping` and `use_sim_time` (only false is supported).
    pub fn take(params: &mut Params) -> Result<CommonParams, RosError> {
        let text = params.get_checked("service_mapping", "auto".to_owned(), |s: &String| {
            parse_service_mapping(s).map(|_| ())
        })?;
        let service_mapping =
            parse_service_mapping(&text).map_err(|why| params.invalid("service_mapping", why))?;
        params.get_checked("use_sim_time", false, |v: &bool| {
            if *v {
                Err("simulated time is not supported; the nodes use the wall clock".into())
            } else {
                Ok(())
            }
        })?;
        Ok(CommonParams { service_mapping })
    }
}

/// A node's identity and name resolution, before any DDS entity exists.
#[derive(Debug, Clone)]
pub struct NodeSpec {
    /// Base name.
    pub name: String,
    /// Absolute namespace.
    pub namespace: String,
    /// The parsed arguments.
    pub args: RosArgs,
}

fn join(ns: &str, rest: &str) -> String {
    if ns == "/" {
        format!("/{rest}")
    } else {
        format!("{ns}/{rest}")
    }
}

impl NodeSpec {
    /// From the process arguments (after the program name); installs logging.
    pub fn from_args<I: IntoIterator<Item = String>>(
        default_name: &str,
        args: I,
    ) -> Result<(NodeSpec, Params), RosError> {
        let args = RosArgs::parse(args)?;
        init_logging(args.log_level);
        if let Some(extra) = args.other.first() {
            return Err(RosError::Args {
                arg: extra.clone(),
                why: "unexpected argument; give settings as --ros-args -p name:=value".into(),
            });
        }
        let name = args.node_name(default_name);
        let namespace = args.namespace();
        let spec = NodeSpec {
            name,
            namespace,
            args,
        };
        NodeName::new(&spec.namespace, &spec.name).map_err(|e| RosError::Name {
            name: spec.fully_qualified_name(),
            why: format!("{e:?}"),
        })?;
        let given = spec.args.parameters(&spec.name, &spec.namespace)?;
        let params = Params::new(spec.fully_qualified_name(), given);
        Ok((spec, params))
    }

    /// `/ns/name`.
    pub fn fully_qualified_name(&self) -> String {
        join(&self.namespace, &self.name)
    }

    fn expand(&self, name: &str) -> String {
        if name.starts_with('/') {
            name.to_owned()
        } else if let Some(rest) = name.strip_prefix("~/") {
            join(&self.fully_qualified_name(), rest)
        } else {
            join(&self.namespace, name)
        }
    }

    /// A topic or service name as the node uses it → its absolute name after remapping
    /// (the first matching `-r from:=to` rule wins, as in rcl).
    pub fn resolve(&self, name: &str) -> String {
        let expanded = self.expand(name);
        for r in &self.args.remaps {
            if self.expand(&r.from) == expanded {
                return self.expand(&r.to);
            }
        }
        expanded
    }
}

/// A running node: DDS context, ros2-client node, shutdown flag.
pub struct RosNode {
    /// Identity and names.
    pub spec: NodeSpec,
    /// ros2-client node (`None` only while the node is dropped).
    node: Option<Node>,
    /// Services' wire mapping.
    pub service_mapping: Mapping,
    shutdown: Arc<AtomicBool>,
    /// Run-time parameter sets the parameter services took, oldest first, for the node's loop.
    changes: Arc<Mutex<Vec<(String, ParameterValue)>>>,
    /// The parameter services in the node's own mapping (`auto`, `cyclone`); `None` when
    /// ros2-client's Spinner serves them (`enhanced`, `basic`).
    parameter_services: Option<crate::param_services::ParameterServices>,
    /// The thread running ros2-client's Spinner (graph, /clock; the parameter services in
    /// the `enhanced` and `basic` mappings).
    spinner: Option<std::thread::JoinHandle<()>>,
    _context: Context,
}

impl Drop for RosNode {
    /// Stops the parameter services' thread and the Spinner and waits for both, so their DDS
    /// entities are dropped before the node's other DDS entities and the process exits.
    fn drop(&mut self) {
        // stops and joins the parameter services' thread
        drop(self.parameter_services.take());
        // dropping the ros2-client node tells its Spinner to stop
        drop(self.node.take());
        if let Some(handle) = self.spinner.take() {
            if handle.join().is_err() {
                log::error!("the ros2-client Spinner's thread panicked");
            }
        }
    }
}

/// Node options offering `declared` over the parameter services: once `armed`, a `set`
/// passes [`Declared::check_set`], then lands in `changes` for the node's loop. Before (while
/// ros2-client's store takes the declared values, through the same validator and action)
/// everything passes and nothing is queued: these are the values the node runs with.
/// `spinner_serves`: ros2-client's Spinner serves the parameter services (else the node
/// serves them itself, `crate::param_services`).
fn parameter_options(
    declared: Declared,
    changes: &Arc<Mutex<Vec<(String, ParameterValue)>>>,
    armed: &Arc<AtomicBool>,
    spinner_serves: bool,
) -> NodeOptions {
    let mut options = NodeOptions::new()
        .enable_rosout(true)
        .start_parameter_services(spinner_serves);
    for (name, value) in &declared.values {
        // not set = nothing to show (an optional parameter that was not given);
        // use_sim_time is ros2-client's own built-in parameter
        if *value != ParameterValue::NotSet && name != "use_sim_time" {
            options = options.declare_parameter(name, value.clone());
        }
    }
    let sink = Arc::clone(changes);
    let (armed_check, armed_action) = (Arc::clone(armed), Arc::clone(armed));
    options
        .parameter_validator(Box::new(move |name, value| {
            if armed_check.load(Ordering::Acquire) {
                declared.check_set(name, value)
            } else {
                Ok(())
            }
        }))
        .parameter_set_action(Box::new(move |name, value| {
            if !armed_action.load(Ordering::Acquire) {
                return Ok(());
            }
            // a poisoned lock means the node's loop panicked: the node is going down anyway
            match sink.lock() {
                Ok(mut queue) => {
                    queue.push((name.to_owned(), value.clone()));
                    Ok(())
                }
                Err(_) => Err("the node is shutting down".to_owned()),
            }
        }))
}

impl std::fmt::Debug for RosNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RosNode")
            .field("name", &self.spec.fully_qualified_name())
            .finish_non_exhaustive()
    }
}

fn ros_name(full: &str) -> Result<Name, RosError> {
    Name::parse(full).map_err(|e| RosError::Name {
        name: full.to_owned(),
        why: format!("{e:?}"),
    })
}

fn type_name<M: RosMessage>() -> MessageTypeName {
    let (pkg, ty) = M::TYPE_NAME.split_once('/').unwrap_or(("", M::TYPE_NAME));
    MessageTypeName::new(pkg, ty)
}

/// REP 2011 hashes of the types that ros2-client's own endpoints use (`ros_discovery_info`,
/// `/rosout`, `/parameter_events`, the six parameter services), which have no
/// [`RosMessage`] description here: rosidl's hashes as the ROS 2 Kilted wheels ship them
/// (`share/<pkg>/<kind>/<Type>.json`), checked against the venv by
/// `nodes/uv_ros_common/tests/type_hashes.rs`. Set on the participant before ros2-client creates
/// those endpoints.
pub const ROS2_CLIENT_TYPE_HASHES: [(&str, &str); 15] = [
    (
        "rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_",
        "RIHS01_91a0593bacdcc50ea9bdcf849a938b128412cc1ea821245c663bcd26f83c295e",
    ),
    (
        "rcl_interfaces::msg::dds_::Log_",
        "RIHS01_e28ce254ca8abc06abf92773b74602cdbf116ed34fbaf294fb9f81da9f318eac",
    ),
    (
        "rcl_interfaces::msg::dds_::ParameterEvent_",
        "RIHS01_043e627780fcad87a22d225bc2a037361dba713fca6a6b9f4b869a5aa0393204",
    ),
    (
        "rcl_interfaces::srv::dds_::GetParameters_Request_",
        "RIHS01_135a9e1c3d7cebef792f6687d7ddf99949b21a0bd9a320d863a9110a3f5cf4d6",
    ),
    (
        "rcl_interfaces::srv::dds_::GetParameters_Response_",
        "RIHS01_9fa773b46e39cc5d02db6224d8fd520bb9caeeffc2b27c96c1e59431baba9f2a",
    ),
    (
        "rcl_interfaces::srv::dds_::GetParameterTypes_Request_",
        "RIHS01_87d7ec5ef545d4daa289d500025d31fb2437bc8b8365ca367161c4dac4be33fd",
    ),
    (
        "rcl_interfaces::srv::dds_::GetParameterTypes_Response_",
        "RIHS01_ac1335dce67c478e669434f6ac2fbff34fcd529580f272d3006785ba8b54e47f",
    ),
    (
        "rcl_interfaces::srv::dds_::SetParameters_Request_",
        "RIHS01_130d46386b7e84ea9ecf60608a4d83cbe5e5cb7c6cc5b712b7a4e3a6c254e932",
    ),
    (
        "rcl_interfaces::srv::dds_::SetParameters_Response_",
        "RIHS01_7a0e8140a0b8d98308fa81a5403a766e610af29a239caf54b7553227906fc266",
    ),
    (
        "rcl_interfaces::srv::dds_::SetParametersAtomically_Request_",
        "RIHS01_db0bd950ed5ed867a0e90b225e44dea382d762c0762ff3e0ee842190042a59e5",
    ),
    (
        "rcl_interfaces::srv::dds_::SetParametersAtomically_Response_",
        "RIHS01_31b1a38c5b0b9d893ee24da45f69638f4561c78461d82d52750f429b534502b8",
    ),
    (
        "rcl_interfaces::srv::dds_::ListParameters_Request_",
        "RIHS01_a1b0b5d6b967a5b8ac5bc8563c3ea678f349e312a6a4967227c5a96bc5ce38df",
    ),
    (
        "rcl_interfaces::srv::dds_::ListParameters_Response_",
        "RIHS01_31b937b82de3612426be79f231e386259f97e8dc843e3f2845288b4bfa296bdd",
    ),
    (
        "rcl_interfaces::srv::dds_::DescribeParameters_Request_",
        "RIHS01_05dd1c2bc87dec2627105c8070d6f9725c781a4f2ab852975bf105462b82b644",
    ),
    (
        "rcl_interfaces::srv::dds_::DescribeParameters_Response_",
        "RIHS01_ad6747319613c6131589e062e095b469a46cc764f7d0f12a001a49e6cd893995",
    ),
];

/// Announces the REP 2011 type hash `hash` (USER_DATA `typehash=RIHS01_…;`) on every
/// endpoint of DDS type `dds_type` that `participant` creates from now on, as
/// rmw_fastrtps_cpp and rmw_cyclonedds_cpp do (`ros2 topic info -v` shows it; without it,
/// INVALID).
fn announce_type_hash(
    participant: &ros2_client::dds::rustdds::DomainParticipant,
    dds_type: &str,
    hash: &str,
) -> Result<(), RosError> {
    participant
        .set_type_user_data(dds_type, uv_print_msgs::type_hash::user_data(hash))
        .map_err(|e| RosError::dds(format!("announce the type hash of {dds_type}"), e))
}

/// Lists a service's request reader and reply writer, created on the participant directly,
/// among `node`'s endpoints in ros_discovery_info (`ros2 node info` then shows the service;
/// patches/ros2-client-0.12.1-node-endpoints.patch).
pub(crate) fn list_as_own(node: &mut Node, (reader, writer): (GUID, GUID)) {
    node.add_reader(Gid::from(reader));
    node.add_writer(Gid::from(writer));
}

impl RosNode {
    /// Joins the DDS domain (`ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE`) and offers the
    /// parameters the node took (`declared`, from [`Params::finish`]) over the parameter
    /// services.
    pub fn start(
        spec: NodeSpec,
        common: CommonParams,
        declared: Declared,
    ) -> Result<RosNode, RosError> {
        let shutdown = shutdown_flag()?;
        let domain = domain_id_from_env(std::env::var("ROS_DOMAIN_ID").ok().as_deref())?;
        let range = DiscoveryRange::from_env_value(
            std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE")
                .ok()
                .as_deref(),
        )?;
        let mut builder = DomainParticipantBuilder::new(domain);
        if range == DiscoveryRange::Localhost {
            builder = builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
        }
        let participant = builder
            .build()
            .map_err(|e| RosError::dds("create the DDS participant", e))?;
        // ros2-client's own endpoints; its Spinner also reads /clock (builtin_interfaces/Time)
        let clock_hash = uv_print_msgs::type_hash::message_type_hash::<
            uv_print_msgs::builtin_interfaces::Time,
        >();
        let own_types = ROS2_CLIENT_TYPE_HASHES
            .iter()
            .map(|&(t, h)| (t, h.to_owned()))
            .chain([("builtin_interfaces::msg::dds_::Time_", clock_hash)]);
        for (dds_type, hash) in own_types {
            announce_type_hash(&participant, dds_type, &hash)?;
        }
        let context = Context::from_domain_participant(participant)
            .map_err(|e| RosError::dds("create the context", e))?;
        let node_name = NodeName::new(&spec.namespace, &spec.name).map_err(|e| RosError::Name {
            name: spec.fully_qualified_name(),
            why: format!("{e:?}"),
        })?;
        let changes = Arc::new(Mutex::new(Vec::new()));
        let armed = Arc::new(AtomicBool::new(false));
        // the Spinner's parameter servers speak only rmw_fastrtps' form
        let own_parameter_services =
            matches!(common.service_mapping, Mapping::Auto | Mapping::Cyclone);
        let options = parameter_options(declared, &changes, &armed, !own_parameter_services);
        let mut node = context
            .new_node(node_name, options)
            .map_err(|e| RosError::dds("create the node", e))?;
        // from here on a set is a run-time change
        armed.store(true, Ordering::Release);
        let parameter_services = if own_parameter_services {
            let qos: QosPolicies = (&qos_services()).into();
            Some(crate::param_services::ParameterServices::start(
                &context.domain_participant(),
                &mut node,
                &qos,
            )?)
        } else {
            None
        };
        let spinner = node
            .spinner()
            .map_err(|e| RosError::dds("create the ros2-client Spinner", e))?;
        let spinner = std::thread::Builder::new()
            .name("ros2-spinner".into())
            .spawn(move || {
                if let Err(e) = futures::executor::block_on(spinner.spin()) {
                    log::error!("the ros2-client Spinner stopped: {e:?}");
                }
            })
            .map_err(|e| RosError::dds("start the ros2-client Spinner's thread", e))?;
        log::info!(
            "{} up: domain {domain}, discovery {range:?}, services {:?}",
            spec.fully_qualified_name(),
            common.service_mapping
        );
        Ok(RosNode {
            spec,
            node: Some(node),
            service_mapping: common.service_mapping,
            shutdown,
            changes,
            parameter_services,
            spinner: Some(spinner),
            _context: context,
        })
    }

    /// The run-time parameter sets taken since the last call, oldest first (each already
    /// passed the node's check).
    pub fn parameter_changes(&self) -> Vec<(String, ParameterValue)> {
        match self.changes.lock() {
            Ok(mut queue) => std::mem::take(&mut *queue),
            // the thread that serves the parameter services panicked holding the lock:
            // nothing more will arrive
            Err(_) => Vec::new(),
        }
    }

    /// The ros2-client node. Present from [`RosNode::start`] until the node is dropped.
    fn ros_node(&mut self) -> Result<&mut Node, RosError> {
        self.node
            .as_mut()
            .ok_or_else(|| RosError::dds("the node", "is shutting down"))
    }

    /// True once SIGINT/SIGTERM arrived.
    pub fn shutting_down(&self) -> bool {
        self.shutdown.load(Ordering::Relaxed)
    }

    /// The type hash of message `M` on this node's endpoints of it ([`announce_type_hash`]).
    fn announce_message<M: RosMessage>(&self) -> Result<(), RosError> {
        let hash = uv_print_msgs::type_hash::message_type_hash::<M>();
        announce_type_hash(
            &self._context.domain_participant(),
            &type_name::<M>().dds_msg_type(),
            &hash,
        )
    }

    /// The type hashes of service `S`'s request and reply topics: the request topic carries
    /// the hash of Name_Request, the reply topic Name_Response's.
    fn announce_service<S: RosService>(&self) -> Result<(), RosError> {
        let hashes = uv_print_msgs::type_hash::service_topic_type_hashes::<S>();
        let participant = self._context.domain_participant();
        let types = crate::service::service_dds_types(S::PACKAGE, S::NAME);
        for (t, hash) in types.iter().zip(&hashes) {
            announce_type_hash(&participant, t, hash)?;
        }
        Ok(())
    }

    /// Publisher on `name` (resolved) with `qos`.
    pub fn publisher<M: RosMessage + ros2_client::Message>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<Publisher<M>, RosError> {
        self.announce_message::<M>()?;
        let full = self.spec.resolve(name);
        let topic = self
            .ros_node()?
            .create_topic(&ros_name(&full)?, type_name::<M>(), qos)
            .map_err(|e| RosError::dds(format!("topic {full}"), e))?;
        self.ros_node()?
            .create_publisher(&topic, None)
            .map_err(|e| RosError::dds(format!("publisher {full}"), e))
    }

    /// Subscription on `name` (resolved) with `qos`.
    pub fn subscription<M: RosMessage + ros2_client::Message + 'static>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<Subscription<M>, RosError> {
        self.announce_message::<M>()?;
        let full = self.spec.resolve(name);
        let topic = self
            .ros_node()?
            .create_topic(&ros_name(&full)?, type_name::<M>(), qos)
            .map_err(|e| RosError::dds(format!("topic {full}"), e))?;
        self.ros_node()?
            .create_subscription(&topic, None)
            .map_err(|e| RosError::dds(format!("subscription {full}"), e))
    }

    /// Service server for `S` on `name` (resolved), in the configured mapping (see
    /// [`crate::service`]).
    #[allow(clippy::type_complexity)]
    pub fn server<S: RosService>(
        &mut self,
        name: &str,
    ) -> Result<ServiceServer<S::Request, S::Response>, RosError>
    where
        S::Request: ros2_client::Message + Clone + 'static,
        S::Response: ros2_client::Message + 'static,
    {
        self.announce_service::<S>()?;
        let full = self.spec.resolve(name);
        let qos: QosPolicies = (&qos_services()).into();
        let participant = self._context.domain_participant();
        let mapping = match self.service_mapping {
            Mapping::Auto => {
                let s =
                    crate::service::auto_server(&participant, &full, S::PACKAGE, S::NAME, &qos)?;
                list_as_own(self.ros_node()?, s.endpoints());
                return Ok(ServiceServer::Auto(s));
            }
            Mapping::Cyclone => {
                let s =
                    crate::service::cyclone_server(&participant, &full, S::PACKAGE, S::NAME, &qos)?;
                list_as_own(self.ros_node()?, s.endpoints());
                return Ok(ServiceServer::Cyclone(s));
            }
            Mapping::Enhanced => ros2_client::ServiceMapping::Enhanced,
            Mapping::Basic => ros2_client::ServiceMapping::Basic,
        };
        self.ros_node()?
            .create_server::<S::Request, S::Response>(
                mapping,
                &ros_name(&full)?,
                &ServiceTypeName::new(S::PACKAGE, S::NAME),
                qos_services(),
                qos_services(),
            )
            .map(ServiceServer::Ros2)
            .map_err(|e| RosError::dds(format!("service {full}"), e))
    }

    /// Service client for `S` on `name` (resolved).
    #[allow(clippy::type_complexity)]
    pub fn client<S: RosService>(
        &mut self,
        name: &str,
    ) -> Result<Client<S::Request, S::Response>, RosError>
    where
        S::Request: ros2_client::Message + Clone + 'static,
        S::Response: ros2_client::Message + 'static,
    {
        self.announce_service::<S>()?;
        let full = self.spec.resolve(name);
        let mapping = self.service_mapping.for_client();
        self.ros_node()?
            .create_client::<S::Request, S::Response>(
                mapping,
                &ros_name(&full)?,
                &ServiceTypeName::new(S::PACKAGE, S::NAME),
                qos_services(),
                qos_services(),
            )
            .map_err(|e| RosError::dds(format!("client {full}"), e))
    }
}

/// Waits for readable sources: a mio poll over what the node registered, woken at least
/// every `tick` so the shutdown flag and timers are seen.
pub struct Waiter {
    poll: Poll,
    events: Events,
    next: usize,
    tick: Duration,
}

impl std::fmt::Debug for Waiter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Waiter")
            .field("tick", &self.tick)
            .finish_non_exhaustive()
    }
}

impl Waiter {
    /// A waiter that wakes at least every `tick`.
    pub fn new(tick: Duration) -> Result<Waiter, RosError> {
        Ok(Waiter {
            poll: Poll::new().map_err(|e| RosError::dds("create the poll", e))?,
            events: Events::with_capacity(64),
            next: 0,
            tick,
        })
    }

    /// Registers a subscription, server or client.
    pub fn register<S: ros2_client::dds::rustdds::mio1::event::Source>(
        &mut self,
        source: &mut S,
    ) -> Result<(), RosError> {
        self.next += 1;
        self.poll
            .registry()
            .register(source, Token(self.next), Interest::READABLE)
            .map_err(|e| RosError::dds("register with the poll", e))
    }

    /// Blocks until something is readable or `tick` passed. Callers then drain every source
    /// (the sources are edge-triggered).
    pub fn wait(&mut self) {
        if let Err(e) = self.poll.poll(&mut self.events, Some(self.tick)) {
            if e.kind() != std::io::ErrorKind::Interrupted {
                log::warn!("poll: {e}");
                std::thread::sleep(self.tick);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn spec(args: &str) -> NodeSpec {
        NodeSpec::from_args("planner", args.split_whitespace().map(str::to_owned))
            .unwrap()
            .0
    }

    #[test]
    fn names_resolve_with_namespace_and_remaps() {
        let s = spec("--ros-args -r __ns:=/cell1 -r planned_trajectory:=/other/traj -r /abs:=rel");
        assert_eq!(s.fully_qualified_name(), "/cell1/planner");
        assert_eq!(s.resolve("reference_path"), "/cell1/reference_path");
        assert_eq!(s.resolve("planned_trajectory"), "/other/traj");
        assert_eq!(s.resolve("/abs"), "/cell1/rel");
        assert_eq!(s.resolve("~/status"), "/cell1/planner/status");
        let s = spec("--ros-args -r __node:=p2");
        assert_eq!(s.resolve("plan_path"), "/plan_path");
        assert_eq!(s.fully_qualified_name(), "/p2");
    }

    #[test]
    fn environment_values() {
        assert_eq!(domain_id_from_env(None).unwrap(), 0);
        assert_eq!(domain_id_from_env(Some("42")).unwrap(), 42);
        assert!(domain_id_from_env(Some("300"))
            .unwrap_err()
            .to_string()
            .contains("ROS_DOMAIN_ID=300"));
        assert_eq!(
            DiscoveryRange::from_env_value(Some("LOCALHOST")).unwrap(),
            DiscoveryRange::Localhost
        );
        assert_eq!(
            DiscoveryRange::from_env_value(None).unwrap(),
            DiscoveryRange::Subnet
        );
        assert!(DiscoveryRange::from_env_value(Some("MOON")).is_err());
    }

    #[test]
    fn service_mapping_parameter() {
        let (_, mut p) = NodeSpec::from_args(
            "n",
            ["--ros-args", "-p", "service_mapping:=enhanced"].map(String::from),
        )
        .unwrap();
        assert_eq!(
            CommonParams::take(&mut p).unwrap().service_mapping,
            Mapping::Enhanced
        );
        let (_, mut p) = NodeSpec::from_args(
            "n",
            ["--ros-args", "-p", "service_mapping:=zenoh"].map(String::from),
        )
        .unwrap();
        let e = CommonParams::take(&mut p).unwrap_err().to_string();
        assert!(e.contains("service_mapping") && e.contains("zenoh"), "{e}");
        let (_, mut p) = NodeSpec::from_args("n", Vec::<String>::new()).unwrap();
        assert_eq!(
            CommonParams::take(&mut p).unwrap().service_mapping,
            Mapping::Auto
        );
        for (text, m) in [
            ("cyclone", Mapping::Cyclone),
            ("basic", Mapping::Basic),
            ("fastrtps", Mapping::Enhanced),
            ("AUTO", Mapping::Auto),
        ] {
            assert_eq!(parse_service_mapping(text).unwrap(), m);
        }
    }
}
