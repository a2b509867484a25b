//! Service servers. With `service_mapping: cyclone` (the default) the server speaks
//! rmw_cyclonedds_cpp's wire form itself on two plain DDS topics: requests on
//! `rq/<name>Request` and replies on `rr/<name>Reply`, typed
//! `<pkg>::srv::dds_::<Srv>_Request_` / `_Response_`, each payload led by the client's
//! 8-byte id and an int64 sequence number, which the reply echoes.
//!
//! Why not `ros2_client::Server` for Cyclone: in ros2-client 0.12.1 / RustDDS 0.15.1 every
//! reply carries a `related_sample_identity` inline QoS, and RustDDS writes `DATA_FRAG`
//! submessages with inline QoS one byte off, so replies larger than one UDP datagram (a
//! windshield trajectory is ~0.4 MB) are rejected by Cyclone as malformed. Plain writes
//! carry no inline QoS and fragment correctly. The other mappings (`enhanced` for
//! rmw_fastrtps_cpp, `basic`) use `ros2_client::Server` and share that limit on reply size.

use ros2_client::dds::rustdds::mio1;
use ros2_client::dds::rustdds::no_key::{DataWriter, SimpleDataReader};
use ros2_client::dds::rustdds::{
    CDRDeserializerAdapter, CDRSerializerAdapter, DomainParticipant, QosPolicies, TopicKind,
};
use ros2_client::{Server, ServiceMapping};
use serde::{de::DeserializeOwned, Deserialize, Serialize};

use crate::error::RosError;

/// rmw_cyclonedds' request/reply framing: `cdds_request_header_t` then the message.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Framed<T> {
    /// The client's id (rmw_cyclonedds: derived from its writer GUID).
    pub client_guid: u64,
    /// The client's request sequence number.
    pub sequence_number: i64,
    /// The request or reply.
    pub body: T,
}

/// Where a reply goes.
#[derive(Debug, Clone, Copy)]
pub enum ReplyTo {
    /// rmw_cyclonedds header to echo.
    Cyclone {
        client_guid: u64,
        sequence_number: i64,
    },
    /// ros2-client's request id.
    Ros2(ros2_client::service::request_id::RmwRequestId),
}

/// Cyclone-mapped server on plain topics.
#[allow(missing_debug_implementations)]
pub struct CycloneServer<Req: 'static, Resp: Serialize> {
    reader: SimpleDataReader<Framed<Req>, CDRDeserializerAdapter<Framed<Req>>>,
    writer: DataWriter<Framed<Resp>, CDRSerializerAdapter<Framed<Resp>>>,
}

/// A service server in the configured mapping.
pub enum ServiceServer<
    Req: 'static + Clone + ros2_client::Message,
    Resp: Serialize + ros2_client::Message + 'static,
> {
    /// rmw_cyclonedds_cpp.
    Cyclone(CycloneServer<Req, Resp>),
    /// Any other mapping, through ros2-client.
    Ros2(Server<Req, Resp>),
}

impl<Req, Resp> std::fmt::Debug for ServiceServer<Req, Resp>
where
    Req: 'static + Clone + ros2_client::Message,
    Resp: Serialize + ros2_client::Message + 'static,
{
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ServiceServer::Cyclone(_) => "ServiceServer::Cyclone",
            ServiceServer::Ros2(_) => "ServiceServer::Ros2",
        })
    }
}

/// Creates the Cyclone-mapped server for DDS service `dds_name` (`/plan_path` → topics
/// `rq/plan_pathRequest`, `rr/plan_pathReply`).
pub fn cyclone_server<Req, Resp>(
    participant: &DomainParticipant,
    full_name: &str,
    package: &str,
    service: &str,
    qos: &QosPolicies,
) -> Result<CycloneServer<Req, Resp>, RosError>
where
    Req: DeserializeOwned + 'static,
    Resp: Serialize,
{
    let rel = full_name.trim_start_matches('/');
    let err = |what: &str| {
        let what = format!("{what} of service {full_name}");
        move |e: ros2_client::dds::rustdds::dds::CreateError| RosError::dds(what, e)
    };
    let rq = participant
        .create_topic(
            format!("rq/{rel}Request"),
            format!("{package}::srv::dds_::{service}_Request_"),
            qos,
            TopicKind::NoKey,
        )
        .map_err(err("request topic"))?;
    let rr = participant
        .create_topic(
            format!("rr/{rel}Reply"),
            format!("{package}::srv::dds_::{service}_Response_"),
            qos,
            TopicKind::NoKey,
        )
        .map_err(err("reply topic"))?;
    let subscriber = participant
        .create_subscriber(qos)
        .map_err(err("subscriber"))?;
    let publisher = participant
        .create_publisher(qos)
        .map_err(err("publisher"))?;
    let reader = subscriber
        .create_simple_datareader_no_key::<Framed<Req>, CDRDeserializerAdapter<Framed<Req>>>(
            &rq,
            Some(qos.clone()),
        )
        .map_err(err("request reader"))?;
    let writer = publisher
        .create_datawriter_no_key_cdr::<Framed<Resp>>(&rr, Some(qos.clone()))
        .map_err(err("reply writer"))?;
    Ok(CycloneServer { reader, writer })
}

impl<Req, Resp> ServiceServer<Req, Resp>
where
    Req: 'static + Clone + ros2_client::Message,
    Resp: Serialize + ros2_client::Message + 'static,
{
    /// The next request, if any. Undecodable requests are logged and skipped.
    pub fn receive(&self) -> Option<(ReplyTo, Req)> {
        match self {
            ServiceServer::Cyclone(s) => {
                s.reader.drain_read_notifications();
                loop {
                    match s.reader.try_take_one() {
                        Ok(Some(change)) => {
                            let f = change.sample;
                            return Some((
                                ReplyTo::Cyclone {
                                    client_guid: f.client_guid,
                                    sequence_number: f.sequence_number,
                                },
                                f.body,
                            ));
                        }
                        Ok(None) => return None,
                        Err(e) => log::warn!("unreadable request skipped: {e:?}"),
                    }
                }
            }
            ServiceServer::Ros2(s) => loop {
                match s.receive_request() {
                    Ok(Some((id, req))) => return Some((ReplyTo::Ros2(id), req)),
                    Ok(None) => return None,
                    Err(e) => log::warn!("unreadable request skipped: {e:?}"),
                }
            },
        }
    }

    /// Answers every request waiting now with `handle`. A reply that cannot be sent is
    /// logged under `service` and does not stop the others.
    pub fn answer_pending(&self, service: &str, mut handle: impl FnMut(Req) -> Resp) {
        while let Some((to, req)) = self.receive() {
            let response = handle(req);
            if let Err(e) = self.reply(to, response) {
                log::warn!("{service}: reply failed: {e}");
            }
        }
    }

    /// Sends the reply to a request.
    pub fn reply(&self, to: ReplyTo, response: Resp) -> Result<(), String> {
        match (self, to) {
            (
                ServiceServer::Cyclone(s),
                ReplyTo::Cyclone {
                    client_guid,
                    sequence_number,
                },
            ) => s
                .writer
                .write(
                    Framed {
                        client_guid,
                        sequence_number,
                        body: response,
                    },
                    None,
                )
                .map_err(|e| format!("{:?}", e.forget_data())),
            (ServiceServer::Ros2(s), ReplyTo::Ros2(id)) => {
                s.send_response(id, response).map_err(|e| format!("{e:?}"))
            }
            _ => Err("reply in the wrong service mapping".into()),
        }
    }
}

impl<Req, Resp> mio1::event::Source for ServiceServer<Req, Resp>
where
    Req: 'static + Clone + ros2_client::Message,
    Resp: Serialize + ros2_client::Message + 'static,
{
    fn register(
        &mut self,
        registry: &mio1::Registry,
        token: mio1::Token,
        interests: mio1::Interest,
    ) -> std::io::Result<()> {
        match self {
            ServiceServer::Cyclone(s) => s.reader.register(registry, token, interests),
            ServiceServer::Ros2(s) => s.register(registry, token, interests),
        }
    }

    fn reregister(
        &mut self,
        registry: &mio1::Registry,
        token: mio1::Token,
        interests: mio1::Interest,
    ) -> std::io::Result<()> {
        match self {
            ServiceServer::Cyclone(s) => s.reader.reregister(registry, token, interests),
            ServiceServer::Ros2(s) => s.reregister(registry, token, interests),
        }
    }

    fn deregister(&mut self, registry: &mio1::Registry) -> std::io::Result<()> {
        match self {
            ServiceServer::Cyclone(s) => s.reader.deregister(registry),
            ServiceServer::Ros2(s) => s.deregister(registry),
        }
    }
}

/// True for the mapping this module serves itself.
pub fn is_cyclone(mapping: ServiceMapping) -> bool {
    mapping == ServiceMapping::Cyclone
}
