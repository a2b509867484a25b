//! Service servers, in one of four wire forms (`service_mapping` parameter, [`Mapping`]):
//!
//! * `auto` (the default): one server that answers both forms ROS 2's DDS middlewares use,
//!   each in the form the request came in. rmw_cyclonedds_cpp and rmw_fastrtps_cpp both
//!   send requests on `rq/<name>Request` and take replies on `rr/<name>Reply`, typed
//!   `<pkg>::srv::dds_::<Srv>_Request_` / `_Response_`; they differ in where the request id
//!   travels. Cyclone puts it in the payload (the client's 8-byte id and an int64 sequence
//!   number before the message, echoed in the reply). Fast DDS (and RustDDS's "enhanced"
//!   mapping) sends the bare message with a `related_sample_identity` in the sample's inline
//!   QoS, and the reply carries the request's identity in its own inline QoS. So a request
//!   with a `related_sample_identity` is Fast DDS-style and any other one Cyclone-style; see
//!   [`AutoServer`].
//! * `cyclone`: only rmw_cyclonedds_cpp's form, on plain DDS topics ([`CycloneServer`]).
//! * `enhanced` (rmw_fastrtps_cpp) and `basic` (the RPC-over-DDS header in the payload):
//!   `ros2_client::Server`.
//!
//! Every reply is a plain DDS write; a request that cannot be decoded is logged and skipped,
//! a reply that cannot be sent is logged, and neither holds up the next request. Replies
//! larger than one datagram go out as DATA_FRAG; with inline QoS (the Fast DDS form) that
//! needs the patched RustDDS (docs/dependencies.md).

use std::cell::Cell;
use std::convert::Infallible;

use ros2_client::dds::rustdds::bytes::Bytes;
use ros2_client::dds::rustdds::mio1;
use ros2_client::dds::rustdds::no_key::{
    self as dds_no_key, DataWriter, DeserializerAdapter as _, SerializerAdapter as _,
    SimpleDataReader,
};
use ros2_client::dds::rustdds::rpc::SampleIdentity;
use ros2_client::dds::rustdds::{
    CDRDeserializerAdapter, CDRSerializerAdapter, DomainParticipant, QosPolicies, RTPSEntity as _,
    RepresentationIdentifier, SequenceNumber, Timestamp, TopicKind, WriteOptionsBuilder, GUID,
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

/// The `service_mapping` parameter: which wire form(s) the servers speak.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mapping {
    /// Both rmw_cyclonedds_cpp's and rmw_fastrtps_cpp's form, each request answered in the
    /// form it came in (the default).
    Auto,
    /// rmw_cyclonedds_cpp only.
    Cyclone,
    /// rmw_fastrtps_cpp / Connext extended (ros2-client's `Enhanced`) only.
    Enhanced,
    /// RPC over DDS basic (request header in the payload) only.
    Basic,
}

impl Mapping {
    /// From the parameter's text.
    pub fn parse(text: &str) -> Result<Mapping, String> {
        match text.to_ascii_lowercase().as_str() {
            "auto" => Ok(Mapping::Auto),
            "cyclone" => Ok(Mapping::Cyclone),
            "enhanced" | "fastdds" | "fastrtps" => Ok(Mapping::Enhanced),
            "basic" => Ok(Mapping::Basic),
            _ => Err(
                "expected auto (rmw_cyclonedds_cpp and rmw_fastrtps_cpp clients at once), \
                 cyclone (rmw_cyclonedds_cpp), enhanced (rmw_fastrtps_cpp) or basic"
                    .into(),
            ),
        }
    }

    /// The mapping a ros2-client `Client` uses: `auto` calls in Cyclone's form (what the
    /// nodes did before `auto`; an `auto` server answers it too).
    pub fn for_client(self) -> ServiceMapping {
        match self {
            Mapping::Auto | Mapping::Cyclone => ServiceMapping::Cyclone,
            Mapping::Enhanced => ServiceMapping::Enhanced,
            Mapping::Basic => ServiceMapping::Basic,
        }
    }
}

/// Where a reply goes.
#[derive(Debug, Clone, Copy)]
pub enum ReplyTo {
    /// rmw_cyclonedds header to echo.
    Cyclone {
        client_guid: u64,
        sequence_number: i64,
    },
    /// The identity a Fast DDS-style reply carries as `related_sample_identity`.
    FastDds(SampleIdentity),
    /// ros2-client's request id.
    Ros2(ros2_client::service::request_id::RmwRequestId),
}

/// A payload as it is on the wire (after the encapsulation header), for [`AutoServer`],
/// which decodes and encodes the two forms itself.
#[derive(Debug, Clone)]
pub struct RawPayload {
    bytes: Bytes,
    encoding: RepresentationIdentifier,
}

/// Pass-through (de)serializer adapter for [`RawPayload`].
#[derive(Debug, Clone, Copy)]
pub struct RawAdapter;

/// [`RawAdapter`]'s decoder: copies the bytes.
#[derive(Debug, Clone, Copy)]
pub struct RawDecoder;

const RAW_ENCODINGS: [RepresentationIdentifier; 2] = [
    RepresentationIdentifier::CDR_LE,
    RepresentationIdentifier::CDR_BE,
];

impl dds_no_key::DeserializerAdapter<RawPayload> for RawAdapter {
    type Error = Infallible;
    type Decoded = RawPayload;
    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &RAW_ENCODINGS
    }
    fn transform_decoded(decoded: RawPayload) -> RawPayload {
        decoded
    }
}

impl dds_no_key::DefaultDecoder<RawPayload> for RawAdapter {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

impl<'de> dds_no_key::Decode<'de, RawPayload> for RawDecoder {
    type Error = Infallible;
    fn decode_bytes(
        self,
        input_bytes: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> Result<RawPayload, Infallible> {
        Ok(RawPayload {
            bytes: Bytes::copy_from_slice(input_bytes),
            encoding,
        })
    }
}

impl dds_no_key::SerializerAdapter<RawPayload> for RawAdapter {
    type Error = Infallible;
    fn output_encoding() -> RepresentationIdentifier {
        // what CDRSerializerAdapter's default (little endian) writes
        RepresentationIdentifier::CDR_LE
    }
    fn to_bytes(value: &RawPayload) -> Result<Bytes, Infallible> {
        Ok(value.bytes.clone())
    }
}

/// The server of `service_mapping: auto`: one request reader on `rq/<name>Request` and
/// one reply writer on `rr/<name>Reply` that serve rmw_cyclonedds_cpp and rmw_fastrtps_cpp
/// clients at once.
///
/// Telling the forms apart: rmw_fastrtps_cpp writes every request with a
/// `related_sample_identity` inline QoS (its reply reader's GUID, so that the server can
/// route the reply), rmw_cyclonedds_cpp never sends inline QoS on a request. The payload
/// alone could not tell them apart (the Cyclone header is 16 bytes of numbers), the inline
/// QoS does. A request without one that does not decode with the Cyclone header is tried
/// as a bare message (a Fast DDS-style writer that sends no identity: RustDDS's own
/// fallback), answered with the request's own sample identity.
///
/// Replies: Cyclone-style as a plain write of header + message; Fast DDS-style as the bare
/// message with `related_sample_identity` = the request's (its sequence number filled in
/// from the request's when Fast DDS sends SEQUENCENUMBER_UNKNOWN, as ros2-client does).
/// Every client's reply reader gets every reply on the topic and keeps its own: Fast DDS
/// matches the inline identity, Cyclone the header.
#[allow(missing_debug_implementations)]
pub struct AutoServer {
    reader: SimpleDataReader<RawPayload, RawAdapter>,
    writer: DataWriter<RawPayload, RawAdapter>,
    seen_cyclone: Cell<bool>,
    seen_fastdds: Cell<bool>,
    name: String,
}

impl AutoServer {
    /// The request reader and the reply writer (to list them as the node's).
    pub(crate) fn endpoints(&self) -> (GUID, GUID) {
        (self.reader.guid(), self.writer.guid())
    }
}

/// Cyclone-mapped server on plain topics.
#[allow(missing_debug_implementations)]
pub struct CycloneServer<Req: 'static, Resp: Serialize> {
    reader: SimpleDataReader<Framed<Req>, CDRDeserializerAdapter<Framed<Req>>>,
    writer: DataWriter<Framed<Resp>, CDRSerializerAdapter<Framed<Resp>>>,
}

impl<Req: 'static, Resp: Serialize> CycloneServer<Req, Resp> {
    /// The request reader and the reply writer (to list them as the node's).
    pub(crate) fn endpoints(&self) -> (GUID, GUID) {
        (self.reader.guid(), self.writer.guid())
    }
}

/// A service server in the configured mapping.
pub enum ServiceServer<
    Req: 'static + Clone + ros2_client::Message,
    Resp: Serialize + ros2_client::Message + 'static,
> {
    /// Both rmw_cyclonedds_cpp's and rmw_fastrtps_cpp's form.
    Auto(AutoServer),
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
            ServiceServer::Auto(_) => "ServiceServer::Auto",
            ServiceServer::Cyclone(_) => "ServiceServer::Cyclone",
            ServiceServer::Ros2(_) => "ServiceServer::Ros2",
        })
    }
}

/// The DDS type names of service `package/service`'s request and response topics, as every
/// ROS 2 RMW names them.
pub(crate) fn service_dds_types(package: &str, service: &str) -> [String; 2] {
    [
        format!("{package}::srv::dds_::{service}_Request_"),
        format!("{package}::srv::dds_::{service}_Response_"),
    ]
}

/// The request and reply topics of ROS 2 service `full_name` (`/plan_path` → topics
/// `rq/plan_pathRequest`, `rr/plan_pathReply`), with a subscriber and a publisher.
fn service_entities(
    participant: &DomainParticipant,
    full_name: &str,
    package: &str,
    service: &str,
    qos: &QosPolicies,
) -> Result<
    (
        ros2_client::dds::rustdds::Topic,
        ros2_client::dds::rustdds::Topic,
        ros2_client::dds::rustdds::Subscriber,
        ros2_client::dds::rustdds::Publisher,
    ),
    RosError,
> {
    let rel = full_name.trim_start_matches('/');
    let [request_type, response_type] = service_dds_types(package, service);
    let err = |what: &str| {
        let what = format!("{what} of service {full_name}");
        move |e: ros2_client::dds::rustdds::dds::CreateError| RosError::dds(what, e)
    };
    let rq = participant
        .create_topic(
            format!("rq/{rel}Request"),
            request_type,
            qos,
            TopicKind::NoKey,
        )
        .map_err(err("request topic"))?;
    let rr = participant
        .create_topic(
            format!("rr/{rel}Reply"),
            response_type,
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
    Ok((rq, rr, subscriber, publisher))
}

fn create_error(
    full_name: &str,
    what: &str,
) -> impl FnOnce(ros2_client::dds::rustdds::dds::CreateError) -> RosError {
    let what = format!("{what} of service {full_name}");
    move |e| RosError::dds(what, e)
}

/// Creates the Cyclone-mapped server for ROS 2 service `full_name`.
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
    let (rq, rr, subscriber, publisher) =
        service_entities(participant, full_name, package, service, qos)?;
    let err = |what: &str| create_error(full_name, what);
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

/// Creates the `auto` server for ROS 2 service `full_name`.
pub fn auto_server(
    participant: &DomainParticipant,
    full_name: &str,
    package: &str,
    service: &str,
    qos: &QosPolicies,
) -> Result<AutoServer, RosError> {
    let (rq, rr, subscriber, publisher) =
        service_entities(participant, full_name, package, service, qos)?;
    let reader = subscriber
        .create_simple_datareader_no_key::<RawPayload, RawAdapter>(&rq, Some(qos.clone()))
        .map_err(create_error(full_name, "request reader"))?;
    let writer = publisher
        .create_datawriter_no_key::<RawPayload, RawAdapter>(&rr, Some(qos.clone()))
        .map_err(create_error(full_name, "reply writer"))?;
    Ok(AutoServer {
        reader,
        writer,
        seen_cyclone: Cell::new(false),
        seen_fastdds: Cell::new(false),
        name: full_name.to_owned(),
    })
}

/// Why a request could not be read, in the `auto` server.
#[derive(Debug, thiserror::Error)]
pub enum DecodeError {
    /// With a `related_sample_identity`, the payload is not the bare request.
    #[error("Fast DDS-style request (related_sample_identity in inline QoS) does not decode: {0}")]
    FastDds(String),
    /// Without one, the payload is neither header + request nor the bare request.
    #[error("request without related_sample_identity decodes neither with rmw_cyclonedds' header ({cyclone}) nor bare ({bare})")]
    Neither {
        /// The error with the Cyclone header.
        cyclone: String,
        /// The error as a bare message.
        bare: String,
    },
}

/// Decodes one request in whichever form it came: `related` is the sample's
/// `related_sample_identity` inline QoS, `own` its own sample identity (writer GUID, sequence number).
pub fn decode_request<Req: DeserializeOwned>(
    payload: &RawPayload,
    related: Option<SampleIdentity>,
    own: SampleIdentity,
) -> Result<(ReplyTo, Req), DecodeError> {
    let bare = || {
        CDRDeserializerAdapter::<Req>::from_bytes(&payload.bytes, payload.encoding)
            .map_err(|e| e.to_string())
    };
    if let Some(mut id) = related {
        if id.sequence_number == SequenceNumber::UNKNOWN {
            id.sequence_number = own.sequence_number;
        }
        return bare()
            .map(|req| (ReplyTo::FastDds(id), req))
            .map_err(DecodeError::FastDds);
    }
    match CDRDeserializerAdapter::<Framed<Req>>::from_bytes(&payload.bytes, payload.encoding) {
        Ok(f) => Ok((
            ReplyTo::Cyclone {
                client_guid: f.client_guid,
                sequence_number: f.sequence_number,
            },
            f.body,
        )),
        Err(cyclone) => match bare() {
            Ok(req) => Ok((ReplyTo::FastDds(own), req)),
            Err(bare) => Err(DecodeError::Neither {
                cyclone: cyclone.to_string(),
                bare,
            }),
        },
    }
}

/// Encodes a reply in the form `to` asks for: the payload and the `related_sample_identity`
/// to send with it.
pub fn encode_reply<Resp: Serialize>(
    to: ReplyTo,
    response: Resp,
) -> Result<(RawPayload, Option<SampleIdentity>), String> {
    let (bytes, related) = match to {
        ReplyTo::Cyclone {
            client_guid,
            sequence_number,
        } => (
            CDRSerializerAdapter::<Framed<Resp>>::to_bytes(&Framed {
                client_guid,
                sequence_number,
                body: response,
            }),
            None,
        ),
        ReplyTo::FastDds(id) => (CDRSerializerAdapter::<Resp>::to_bytes(&response), Some(id)),
        ReplyTo::Ros2(_) => return Err("a ros2-client request id in the auto mapping".into()),
    };
    let bytes = bytes.map_err(|e| format!("encoding the reply: {e}"))?;
    Ok((
        RawPayload {
            bytes,
            encoding: CDRSerializerAdapter::<Resp>::output_encoding(),
        },
        related,
    ))
}

impl AutoServer {
    fn receive<Req: DeserializeOwned>(&self) -> Option<(ReplyTo, Req)> {
        self.reader.drain_read_notifications();
        loop {
            let change = match self.reader.try_take_one() {
                Ok(Some(change)) => change,
                Ok(None) => return None,
                Err(e) => {
                    log::warn!("{}: unreadable request skipped: {e:?}", self.name);
                    continue;
                }
            };
            let own = SampleIdentity {
                writer_guid: change.writer_guid,
                sequence_number: change.sequence_number,
            };
            let related = change.write_options.related_sample_identity();
            match decode_request::<Req>(&change.sample, related, own) {
                Ok((to, req)) => {
                    let (seen, form) = match to {
                        ReplyTo::Cyclone { .. } => (
                            &self.seen_cyclone,
                            "rmw_cyclonedds-style (request id in the payload)",
                        ),
                        _ => (
                            &self.seen_fastdds,
                            "rmw_fastrtps-style (sample identity in inline QoS)",
                        ),
                    };
                    if !seen.replace(true) {
                        log::info!(
                            "{}: first {form} request, from writer {:?}",
                            self.name,
                            own.writer_guid
                        );
                    }
                    return Some((to, req));
                }
                Err(e) => log::warn!(
                    "{}: unreadable request skipped (writer {:?}): {e}",
                    self.name,
                    own.writer_guid
                ),
            }
        }
    }

    fn reply<Resp: Serialize>(&self, to: ReplyTo, response: Resp) -> Result<(), String> {
        let (payload, related) = encode_reply(to, response)?;
        let options = WriteOptionsBuilder::new()
            .source_timestamp(Timestamp::now())
            .related_sample_identity_opt(related)
            .build();
        self.writer
            .write_with_options(payload, options)
            .map(|_| ())
            .map_err(|e| format!("{:?}", e.forget_data()))
    }
}

impl<Req, Resp> ServiceServer<Req, Resp>
where
    Req: 'static + Clone + ros2_client::Message,
    Resp: Serialize + ros2_client::Message + 'static,
{
    /// The request reader and the reply writer, where this crate created them (the `auto`
    /// and `cyclone` mappings; ros2-client lists its own servers as the node's).
    pub(crate) fn endpoints(&self) -> Option<(GUID, GUID)> {
        match self {
            ServiceServer::Auto(s) => Some(s.endpoints()),
            ServiceServer::Cyclone(s) => Some(s.endpoints()),
            ServiceServer::Ros2(_) => None,
        }
    }

    /// The next request, if any. Undecodable requests are logged and skipped.
    pub fn receive(&self) -> Option<(ReplyTo, Req)> {
        match self {
            ServiceServer::Auto(s) => s.receive(),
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
        self.answer_pending_then(service, |req| (handle(req), ()), |()| {});
    }

    /// [`ServiceServer::answer_pending`] where `handle` also returns work for after the
    /// reply: `after` runs once the reply is sent (or has failed), so that what the
    /// caller is waiting for leaves first (the planner publishes its trajectory topic
    /// there: 0.9 MB that went out before the reply did).
    pub fn answer_pending_then<T>(
        &self,
        service: &str,
        mut handle: impl FnMut(Req) -> (Resp, T),
        mut after: impl FnMut(T),
    ) {
        while let Some((to, req)) = self.receive() {
            let (response, then) = handle(req);
            if let Err(e) = self.reply(to, response) {
                log::warn!("{service}: reply failed: {e}");
            }
            after(then);
        }
    }

    /// Sends the reply to a request.
    pub fn reply(&self, to: ReplyTo, response: Resp) -> Result<(), String> {
        match (self, to) {
            (ServiceServer::Auto(s), to) => s.reply(to, response),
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
            ServiceServer::Auto(s) => s.reader.register(registry, token, interests),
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
            ServiceServer::Auto(s) => s.reader.reregister(registry, token, interests),
            ServiceServer::Cyclone(s) => s.reader.reregister(registry, token, interests),
            ServiceServer::Ros2(s) => s.reregister(registry, token, interests),
        }
    }

    fn deregister(&mut self, registry: &mio1::Registry) -> std::io::Result<()> {
        match self {
            ServiceServer::Auto(s) => s.reader.deregister(registry),
            ServiceServer::Cyclone(s) => s.reader.deregister(registry),
            ServiceServer::Ros2(s) => s.deregister(registry),
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use ros2_client::dds::rustdds::GUID;

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct Req {
        method: String,
        values: Vec<f64>,
    }

    fn req() -> Req {
        Req {
            method: "gail-sac".into(),
            values: vec![1.5, -2.0],
        }
    }

    fn payload<T: Serialize>(v: &T) -> RawPayload {
        RawPayload {
            bytes: CDRSerializerAdapter::<T>::to_bytes(v).unwrap(),
            encoding: RepresentationIdentifier::CDR_LE,
        }
    }

    fn identity(byte: u8, seq: i64) -> SampleIdentity {
        SampleIdentity {
            writer_guid: GUID::from_bytes([byte; 16]),
            sequence_number: SequenceNumber::new(seq),
        }
    }

    #[test]
    fn a_request_with_the_cyclone_header_is_answered_in_cyclone_form() {
        let framed = Framed {
            client_guid: 0x0123_4567_89ab_cdef,
            sequence_number: 42,
            body: req(),
        };
        let (to, r) = decode_request::<Req>(&payload(&framed), None, identity(1, 7)).unwrap();
        assert_eq!(r, req());
        let ReplyTo::Cyclone {
            client_guid,
            sequence_number,
        } = to
        else {
            panic!("{to:?}")
        };
        assert_eq!((client_guid, sequence_number), (0x0123_4567_89ab_cdef, 42));
        // the reply: the same header, then the message, and no inline QoS
        let (reply, related) = encode_reply(to, req()).unwrap();
        assert!(related.is_none());
        let back: Framed<Req> =
            CDRDeserializerAdapter::<Framed<Req>>::from_bytes(&reply.bytes, reply.encoding)
                .unwrap();
        assert_eq!(
            (back.client_guid, back.sequence_number, back.body),
            (0x0123_4567_89ab_cdef, 42, req())
        );
    }

    #[test]
    fn a_request_with_a_related_sample_identity_is_answered_in_fast_dds_form() {
        // the same bytes a Cyclone client would send are still read as bare when the inline
        // QoS says Fast DDS: the inline QoS decides, not the payload
        let unknown = SampleIdentity {
            writer_guid: GUID::from_bytes([9; 16]),
            sequence_number: SequenceNumber::UNKNOWN,
        };
        let (to, r) =
            decode_request::<Req>(&payload(&req()), Some(unknown), identity(1, 7)).unwrap();
        assert_eq!(r, req());
        let ReplyTo::FastDds(id) = to else {
            panic!("{to:?}")
        };
        // Fast DDS sends SEQUENCENUMBER_UNKNOWN: the request's own number is used
        assert_eq!(id.writer_guid, GUID::from_bytes([9; 16]));
        assert_eq!(id.sequence_number, SequenceNumber::new(7));
        let (reply, related) = encode_reply(to, req()).unwrap();
        assert_eq!(related, Some(id));
        let back: Req =
            CDRDeserializerAdapter::<Req>::from_bytes(&reply.bytes, reply.encoding).unwrap();
        assert_eq!(back, req());

        let (to, _) =
            decode_request::<Req>(&payload(&req()), Some(identity(3, 11)), identity(1, 7)).unwrap();
        assert!(
            matches!(to, ReplyTo::FastDds(id) if id == identity(3, 11)),
            "{to:?}"
        );
    }

    #[test]
    fn undecodable_requests_are_errors_with_both_reasons() {
        let junk = RawPayload {
            bytes: Bytes::from_static(&[1, 2, 3]),
            encoding: RepresentationIdentifier::CDR_LE,
        };
        let e = decode_request::<Req>(&junk, None, identity(1, 1)).unwrap_err();
        assert!(matches!(e, DecodeError::Neither { .. }), "{e}");
        let e = decode_request::<Req>(&junk, Some(identity(2, 2)), identity(1, 1)).unwrap_err();
        assert!(matches!(e, DecodeError::FastDds(_)), "{e}");
        // an empty payload (rclpy cannot send one, a raw DDS writer can)
        let empty = RawPayload {
            bytes: Bytes::new(),
            encoding: RepresentationIdentifier::CDR_LE,
        };
        assert!(decode_request::<Req>(&empty, None, identity(1, 1)).is_err());
    }

    #[test]
    fn the_mapping_parameter() {
        assert_eq!(Mapping::parse("auto").unwrap(), Mapping::Auto);
        assert_eq!(Mapping::parse("Cyclone").unwrap(), Mapping::Cyclone);
        assert_eq!(Mapping::parse("fastdds").unwrap(), Mapping::Enhanced);
        let e = Mapping::parse("zenoh").unwrap_err();
        assert!(e.contains("auto") && e.contains("cyclone"), "{e}");
        assert_eq!(Mapping::Auto.for_client(), ServiceMapping::Cyclone);
    }
}
