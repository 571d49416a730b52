//! Typed ports: an [`Outbox`] publishes one stream and wakes its receivers; an [`Inbox`]
//! receives it, checks that messages belong to this run and counts what was lost.

use std::cell::Cell;
use std::marker::PhantomData;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use thiserror::Error;

use super::names::{RunPrefix, Side, iceoryx_config, side_service_name};
use super::settings::ServiceSettings;
use super::streams::{Header, Stream, StreamKind};
use crate::messages::{FLAG_END_OF_STREAM, Stamps, monotonic_ns};

/// A transport failure, naming the service it happened on.
#[derive(Debug, Error)]
pub enum TransportError {
    #[error("cannot create the iceoryx2 node `{node}`: {message}")]
    Node { node: String, message: String },
    #[error("service `{service}`: cannot {action}: {message}")]
    Service {
        service: String,
        action: &'static str,
        message: String,
    },
    #[error("service `{service}`: a receiver did not take a message within {waited:?} (stalled or dead)")]
    Undeliverable { service: String, waited: Duration },
    #[error("service `{service}`: message from another run (run id {found:x}, expected {expected:x})")]
    ForeignRun { service: String, found: u64, expected: u64 },
}

fn service_err(service: &str, action: &'static str, e: impl std::fmt::Debug) -> TransportError {
    TransportError::Service {
        service: service.to_string(),
        action,
        message: format!("{e:?}"),
    }
}

/// A node of the run `prefix`, named `name` (stage names show up in iceoryx2's node list).
pub fn open_node(prefix: &RunPrefix, name: &str) -> Result<Node<ipc::Service>, TransportError> {
    let err = |message: String| TransportError::Node {
        node: name.to_string(),
        message,
    };
    let node_name = NodeName::new(name).map_err(|e| err(format!("{e:?}")))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(&iceoryx_config(prefix))
        .create::<ipc::Service>()
        .map_err(|e| err(format!("{e:?}")))
}

type PubSub<S> = publish_subscribe::PortFactory<ipc::Service, [<S as Stream>::Record], <S as Stream>::Header>;

/// Opens (`settings: None`, the service must exist) or creates a stream's services.
fn services<S: Stream>(
    node: &Node<ipc::Service>,
    name: &str,
    settings: Option<&ServiceSettings>,
) -> Result<(PubSub<S>, event::PortFactory<ipc::Service>), TransportError> {
    let service_name = ServiceName::new(name).map_err(|e| service_err(name, "name", e))?;
    let builder = node
        .service_builder(&service_name)
        .publish_subscribe::<[S::Record]>()
        .user_header::<S::Header>();
    let pubsub = match settings {
        Some(s) => builder
            .max_publishers(s.max_publishers)
            .max_subscribers(s.max_subscribers)
            .max_nodes(s.max_nodes)
            .subscriber_max_buffer_size(s.buffer)
            .subscriber_max_borrowed_samples(s.borrowed)
            .history_size(0)
            .enable_safe_overflow(s.safe_overflow)
            .create()
            .map_err(|e| service_err(name, "create", e))?,
        None => builder.open().map_err(|e| service_err(name, "open", e))?,
    };
    let events = node.service_builder(&service_name).event();
    let events = match settings {
        Some(s) => events
            .max_notifiers(s.max_publishers)
            .max_listeners(s.max_subscribers)
            .max_nodes(s.max_nodes)
            .create()
            .map_err(|e| service_err(name, "create event", e))?,
        None => events.open().map_err(|e| service_err(name, "open event", e))?,
    };
    Ok((pubsub, events))
}

/// The services of one stream, created by the launcher with the settings of
/// [`ServiceSettings::of`] and kept alive for the run.
pub struct StreamServices {
    _pubsub: Box<dyn std::any::Any>,
    _events: event::PortFactory<ipc::Service>,
    pub name: String,
}

impl StreamServices {
    /// Creates the services of stream `S` (view `view`) with `settings`.
    pub fn create<S: Stream>(
        node: &Node<ipc::Service>,
        prefix: &RunPrefix,
        view: Option<u16>,
        settings: &ServiceSettings,
    ) -> Result<StreamServices, TransportError> {
        Self::create_side::<S>(node, prefix, view, Side::Main, settings)
    }

    /// Creates the services of stream `S` (view `view`) on `side` with `settings`.
    pub fn create_side<S: Stream>(
        node: &Node<ipc::Service>,
        prefix: &RunPrefix,
        view: Option<u16>,
        side: Side,
        settings: &ServiceSettings,
    ) -> Result<StreamServices, TransportError> {
        let name = side_service_name(prefix, S::KIND, view, side);
        let (pubsub, events) = services::<S>(node, &name, Some(settings))?;
        Ok(StreamServices {
            _pubsub: Box::new(pubsub),
            _events: events,
            name,
        })
    }
}

/// Publishes one stream: loans a slice in shared memory, lets the caller fill it in place,
/// stamps and numbers the header, sends and notifies. Lossless: when a receiver's queue is
/// full it waits up to the send timeout, then fails with [`TransportError::Undeliverable`].
pub struct Outbox<S: Stream> {
    service: PubSub<S>,
    publisher: Publisher<ipc::Service, [S::Record], S::Header>,
    notifier: Notifier<ipc::Service>,
    _events: event::PortFactory<ipc::Service>,
    name: String,
    run: u64,
    view: u16,
    sequence: Cell<u32>,
    undeliverable: Arc<AtomicU64>,
    send_timeout: Duration,
    _stream: PhantomData<S>,
}

impl<S: Stream> Outbox<S> {
    /// Opens the publisher of stream `S` (of `view`, if per view) in an existing service.
    /// `initial_slice_len` records are preallocated; longer messages grow the memory unless
    /// `growable` is false.
    pub fn open(
        node: &Node<ipc::Service>,
        prefix: &RunPrefix,
        view: Option<u16>,
        initial_slice_len: usize,
        growable: bool,
        send_timeout: Duration,
    ) -> Result<Outbox<S>, TransportError> {
        Self::open_side(
            node,
            prefix,
            view,
            Side::Main,
            initial_slice_len,
            growable,
            send_timeout,
        )
    }

    /// [`Self::open`] on `side` (a shadow stage publishes on the shadow services).
    pub fn open_side(
        node: &Node<ipc::Service>,
        prefix: &RunPrefix,
        view: Option<u16>,
        side: Side,
        initial_slice_len: usize,
        growable: bool,
        send_timeout: Duration,
    ) -> Result<Outbox<S>, TransportError> {
        let name = side_service_name(prefix, S::KIND, view, side);
        let (service, events) = services::<S>(node, &name, None)?;
        let undeliverable = Arc::new(AtomicU64::new(0));
        let counter = undeliverable.clone();
        let strategy = if growable {
            AllocationStrategy::PowerOfTwo
        } else {
            AllocationStrategy::Static
        };
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(initial_slice_len.max(1))
            .allocation_strategy(strategy)
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(move |info: &BackpressureInfo| {
                if info.elapsed_time < send_timeout {
                    BackpressureAction::Retry
                } else {
                    counter.fetch_add(1, Ordering::Relaxed);
                    BackpressureAction::DiscardDataAndFail
                }
            })
            .create()
            .map_err(|e| service_err(&name, "create publisher", e))?;
        let notifier = events
            .notifier_builder()
            .create()
            .map_err(|e| service_err(&name, "create notifier", e))?;
        Ok(Outbox {
            service,
            publisher,
            notifier,
            _events: events,
            name,
            run: prefix.run_id(),
            view: view.unwrap_or(u16::MAX),
            sequence: Cell::new(0),
            undeliverable,
            send_timeout,
            _stream: PhantomData,
        })
    }

    /// The service's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Subscribers currently connected.
    pub fn subscribers(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    /// Messages a receiver did not take in time (each also failed its send).
    pub fn undeliverable(&self) -> u64 {
        self.undeliverable.load(Ordering::Relaxed)
    }

    /// Sends `len` records for `frame`: `fill` writes the header's stream-specific fields and
    /// the records in place (they start zeroed). `stamps.sent_ns` is set here.
    pub fn send(
        &self,
        frame: u32,
        len: usize,
        stamps: Stamps,
        fill: impl FnOnce(&mut S::Header, &mut [S::Record]),
    ) -> Result<(), TransportError> {
        self.send_flagged(frame, 0, len, stamps, fill)
    }

    /// Sends the end-of-stream marker after `last_frame`.
    pub fn send_end(&self, last_frame: u32) -> Result<(), TransportError> {
        self.send_flagged(last_frame, FLAG_END_OF_STREAM, 0, Stamps::default(), |_, _| {})
    }

    /// Sends a message forwarded from another host as it was sent there: `original`'s frame,
    /// flags, stream-specific header fields and stamps (`sent_ns` included, already moved into
    /// this host's clock, so the receiver's edge spans the hop between hosts), with `fill`
    /// writing the records in place. Run id, count and sequence number are this service's.
    pub fn forward(
        &self,
        original: &S::Header,
        len: usize,
        fill: impl FnOnce(&mut [S::Record]),
    ) -> Result<(), TransportError> {
        let mut sample = self
            .publisher
            .loan_slice(len)
            .map_err(|e| service_err(&self.name, "loan", e))?;
        fill(sample.payload_mut());
        let h = original.stream();
        let mut stamps = h.stamps;
        if stamps.sent_ns == 0 {
            stamps.sent_ns = monotonic_ns();
        }
        self.send_stamped(sample, *original, h.frame, h.flags, stamps)
    }

    fn send_flagged(
        &self,
        frame: u32,
        flags: u16,
        len: usize,
        stamps: Stamps,
        fill: impl FnOnce(&mut S::Header, &mut [S::Record]),
    ) -> Result<(), TransportError> {
        let mut sample = self
            .publisher
            .loan_slice(len)
            .map_err(|e| service_err(&self.name, "loan", e))?;
        let mut header = S::Header::default();
        fill(&mut header, sample.payload_mut());
        self.stamp_and_send(sample, header, frame, flags, stamps)
    }

    /// Writes the stream header, sends `sample` and wakes the receivers.
    fn stamp_and_send(
        &self,
        sample: iceoryx2::sample_mut::SampleMut<ipc::Service, [S::Record], S::Header>,
        header: S::Header,
        frame: u32,
        flags: u16,
        stamps: Stamps,
    ) -> Result<(), TransportError> {
        let stamps = Stamps {
            sent_ns: monotonic_ns(),
            ..stamps
        };
        self.send_stamped(sample, header, frame, flags, stamps)
    }

    /// [`Self::stamp_and_send`] with `stamps` as given.
    fn send_stamped(
        &self,
        mut sample: iceoryx2::sample_mut::SampleMut<ipc::Service, [S::Record], S::Header>,
        mut header: S::Header,
        frame: u32,
        flags: u16,
        stamps: Stamps,
    ) -> Result<(), TransportError> {
        let len = sample.payload().len();
        let sequence = self.sequence.get();
        *header.stream_mut() = crate::messages::StreamHeader {
            run: self.run,
            frame,
            view: self.view,
            flags,
            count: len as u32,
            sequence,
            stamps,
        };
        *sample.user_header_mut() = header;
        match sample.send() {
            Ok(_) => {}
            Err(iceoryx2::port::SendError::UnableToDeliver) => {
                return Err(TransportError::Undeliverable {
                    service: self.name.clone(),
                    waited: self.send_timeout,
                });
            }
            Err(e) => return Err(service_err(&self.name, "send", e)),
        }
        self.sequence.set(sequence.wrapping_add(1));
        self.notifier
            .notify()
            .map_err(|e| service_err(&self.name, "notify", e))?;
        Ok(())
    }
}

impl<S: Stream<Record = u8>> Outbox<S> {
    /// Loans `len` bytes without zeroing them for `fill` to write every one of them (the
    /// launcher decodes frames straight into it), then sends them like [`Self::send`]. When
    /// `fill` fails nothing is sent: the loan goes back to the pool unsent.
    pub fn send_filled<E>(
        &self,
        frame: u32,
        len: usize,
        stamps: Stamps,
        fill: impl FnOnce(&mut S::Header, &mut [u8]) -> Result<(), E>,
    ) -> Result<Result<(), E>, TransportError> {
        let mut sample = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| service_err(&self.name, "loan", e))?;
        let mut header = S::Header::default();
        let payload = sample.payload_mut();
        // SAFETY: the payload lies in an iceoryx2 data segment, a file in /dev/shm mapped with
        // mmap: the kernel hands its pages out zeroed and afterwards they hold earlier
        // messages' bytes, so every byte is an initialised u8 and viewing them as `&mut [u8]`
        // is sound. (`MaybeUninit` only says iceoryx2 promises nothing about their values.)
        let bytes = unsafe { std::slice::from_raw_parts_mut(payload.as_mut_ptr().cast::<u8>(), payload.len()) };
        if let Err(e) = fill(&mut header, bytes) {
            return Ok(Err(e));
        }
        // SAFETY: as above, every byte is initialised; `fill` succeeded, so it wrote them all.
        let sample = unsafe { sample.assume_init() };
        self.stamp_and_send(sample, header, frame, 0, stamps).map(Ok)
    }
}

/// One received message: its header and records, read in place in shared memory.
pub struct Received<S: Stream> {
    sample: Sample<ipc::Service, [S::Record], S::Header>,
    /// The header as checked: a copy, emptied when it disagreed with the payload.
    header: S::Header,
    /// Whether the header disagreed with the payload (then the records read as empty).
    malformed: bool,
    /// CLOCK_MONOTONIC when it was taken off the queue.
    pub received_ns: u64,
}

impl<S: Stream> Received<S> {
    pub fn header(&self) -> &S::Header {
        &self.header
    }
    /// The records; none when the header disagreed with them (see [`Inbox::malformed`]).
    pub fn records(&self) -> &[S::Record] {
        if self.malformed { &[] } else { self.sample.payload() }
    }
    pub fn is_end(&self) -> bool {
        self.header().stream().is_end()
    }
}

/// Receives one stream; checks the run id and counts sequence gaps (lost messages).
pub struct Inbox<S: Stream> {
    service: PubSub<S>,
    subscriber: Subscriber<ipc::Service, [S::Record], S::Header>,
    listener: Listener<ipc::Service>,
    _events: event::PortFactory<ipc::Service>,
    name: String,
    run: u64,
    pub view: Option<u16>,
    /// Next expected sequence number per publisher (every publisher counts from 0).
    next_sequence: std::cell::RefCell<std::collections::HashMap<u128, u32>>,
    /// Opened on running streams (a restarted stage): a publisher's first message sets its count.
    joined_late: bool,
    lost: Cell<u64>,
    malformed: Cell<u64>,
    ended: Cell<bool>,
    _stream: PhantomData<S>,
}

impl<S: Stream> Inbox<S> {
    /// Opens a subscriber of stream `S` (of `view`, if per view) in an existing service.
    pub fn open(node: &Node<ipc::Service>, prefix: &RunPrefix, view: Option<u16>) -> Result<Inbox<S>, TransportError> {
        Self::open_side(node, prefix, view, Side::Main)
    }

    /// [`Self::open`] on `side` (the launcher reads a shadow stage's outputs there).
    pub fn open_side(
        node: &Node<ipc::Service>,
        prefix: &RunPrefix,
        view: Option<u16>,
        side: Side,
    ) -> Result<Inbox<S>, TransportError> {
        let name = side_service_name(prefix, S::KIND, view, side);
        let (service, events) = services::<S>(node, &name, None)?;
        let subscriber = service
            .subscriber_builder()
            .create()
            .map_err(|e| service_err(&name, "create subscriber", e))?;
        let listener = events
            .listener_builder()
            .create()
            .map_err(|e| service_err(&name, "create listener", e))?;
        Ok(Inbox {
            service,
            subscriber,
            listener,
            _events: events,
            name,
            run: prefix.run_id(),
            view,
            next_sequence: Default::default(),
            joined_late: false,
            lost: Cell::new(0),
            malformed: Cell::new(0),
            ended: Cell::new(false),
            _stream: PhantomData,
        })
    }

    /// Marks this inbox as opened on streams already running (a restarted stage): messages
    /// sent before it subscribed are not counted lost.
    pub fn joined_late(mut self) -> Self {
        self.joined_late = true;
        self
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn kind(&self) -> StreamKind {
        S::KIND
    }

    /// The listener to attach to a WaitSet.
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Publishers currently connected (a stage can tell whether an optional input exists).
    pub fn publishers(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }

    /// Messages lost before reaching this inbox (gaps in each publisher's sequence numbers,
    /// counted from its first message on) and messages whose records were dropped because
    /// their header disagreed with them ([`Self::malformed`]).
    pub fn lost(&self) -> u64 {
        self.lost.get() + self.malformed.get()
    }

    /// Messages whose header's sizes disagreed with their payload (a stage in another language
    /// may send one): each was reported on stderr and delivered with no records.
    pub fn malformed(&self) -> u64 {
        self.malformed.get()
    }

    /// Whether the end-of-stream marker has been received.
    pub fn ended(&self) -> bool {
        self.ended.get()
    }

    /// Takes the next message off the queue, if any.
    pub fn receive(&self) -> Result<Option<Received<S>>, TransportError> {
        let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| service_err(&self.name, "receive", e))?
        else {
            return Ok(None);
        };
        let received_ns = monotonic_ns();
        let h = *sample.user_header().stream();
        if h.run != self.run {
            return Err(TransportError::ForeignRun {
                service: self.name.clone(),
                found: h.run,
                expected: self.run,
            });
        }
        let publisher = sample.header().publisher_id().value();
        let mut next = self.next_sequence.borrow_mut();
        // A subscriber that joined a running stream counts gaps from the first message it got.
        let expected = next
            .entry(publisher)
            .or_insert(if self.joined_late { h.sequence } else { 0 });
        self.lost
            .set(self.lost.get() + h.sequence.wrapping_sub(*expected) as u64);
        *expected = h.sequence.wrapping_add(1);
        drop(next);
        if h.is_end() {
            self.ended.set(true);
        }
        let mut header = *sample.user_header();
        let found = sample.payload().len() as u64;
        let malformed = header.expected_records().is_some_and(|n| n != found);
        if malformed {
            self.malformed.set(self.malformed.get() + 1);
            eprintln!(
                "{}: frame {}: the header describes {} records, the payload holds {found}: records dropped",
                self.name,
                h.frame,
                header.expected_records().unwrap_or(0)
            );
            header.describe_empty();
        }
        Ok(Some(Received {
            sample,
            header,
            malformed,
            received_ns,
        }))
    }

    /// Connects to every publisher present now. iceoryx2 connects a subscriber to publishers
    /// only when it looks for samples, and until then a publisher facing a full queue discards
    /// instead of waiting; receiving (or this) establishes the connections.
    pub fn connect(&self) -> Result<(), TransportError> {
        self.subscriber
            .has_samples()
            .map_err(|e| service_err(&self.name, "connect subscriber", e))?;
        Ok(())
    }

    /// Clears pending wake-ups (call after a WaitSet woke for this inbox, before receiving).
    pub fn clear_wakeups(&self) {
        let _ = self.listener.try_wait(|_| {});
    }
}
