//! One WebSocket connection's session: its arm, pose, speed and live simulation.
//! Sessions share nothing.
//!
//! [`serve`] is a loop of two steps: wait for the next [`Event`] (the server stopping, the
//! session idle, a reply or a frame of the live simulation, a client message), then act on
//! it. Every send is bounded (it gives up when the server stops or the client reads nothing
//! for [`Limits::send_stall`]), so nothing a client does holds the server.
//!
//! Stream frames go out behind a window: each is followed by a Ping carrying its number,
//! and while [`FRAME_WINDOW`] frames are unanswered no new one is sent; the newest waits in
//! the simulation's `watch` and goes out when a Pong comes back. A browser answers Pings as
//! it reads, so a slow reader gets the latest state, never a backlog of old ones.

use crate::live::{Frame, Live, Reply, SendError, SimCommand};
use crate::protocol::SimStatus;
use crate::protocol::{
    self, error_json, to_json, ArmMsg, BranchChoice, Command, IkEntry, IkMsg, StateMsg, StaticsMsg,
};
use crate::Limits;
use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket};
use elbow::kinematics::elbow_position;
use elbow::statics::joint_torques;
use elbow::{ik, ik_all, ik_near, Arm, ElbowBranch, Vec2};
use elbow_draw::{fbd, render, Format};
use futures_util::SinkExt;
use serde_json::Value;
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, watch};

/// Largest message accepted (bytes); a larger one closes the connection with code 1009.
pub const MAX_MESSAGE_BYTES: usize = 256 * 1024;
/// Sustained commands per second a session may send.
pub const RATE_PER_SECOND: f64 = 200.0;
/// Burst of commands allowed above the sustained rate.
pub const RATE_BURST: f64 = 400.0;
/// The pose a session starts in (rad): link 1 along +x, link 2 up.
pub const START_POSE: Vec2 = [0.0, std::f64::consts::FRAC_PI_2];
/// Stream frames sent and not yet answered by a Pong, at most.
pub const FRAME_WINDOW: u64 = 4;

/// Close code when the server stops (RFC 6455 "going away").
pub const CLOSE_GOING_AWAY: u16 = 1001;
/// Close code for a message over [`MAX_MESSAGE_BYTES`] (RFC 6455 "message too big").
pub const CLOSE_TOO_BIG: u16 = 1009;
/// Close code for an idle session (private range 4000–4999): no message for
/// [`Limits::session_idle`] and no simulation running.
pub const CLOSE_IDLE: u16 = 4000;
/// Close code for a client that read nothing for [`Limits::send_stall`].
pub const CLOSE_STALLED: u16 = 4001;

/// A token bucket: `RATE_BURST` tokens, refilled at `RATE_PER_SECOND`.
struct Bucket {
    tokens: f64,
    last: Instant,
}

impl Bucket {
    fn take(&mut self) -> bool {
        let now = Instant::now();
        let dt = now.duration_since(self.last).as_secs_f64();
        self.last = now;
        self.tokens = (self.tokens + dt * RATE_PER_SECOND).min(RATE_BURST);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

/// What a session starts from.
pub struct Context {
    /// The arm the session starts with.
    pub arm: Arm,
    /// Turns true when the server stops.
    pub stopping: watch::Receiver<bool>,
    /// Deadlines.
    pub limits: Limits,
}

struct Session {
    arm: Arm,
    q: Vec2,
    speed: f64,
    live: Option<Live>,
    /// The live simulation's newest frame.
    frames: Option<watch::Receiver<Option<Frame>>>,
    /// The live simulation's replies.
    replies: Option<mpsc::Receiver<Reply>>,
    /// Whether the live simulation's last frame said it is running.
    running: bool,
    bucket: Bucket,
}

/// The socket with its bounds: the stop signal, the stall deadline, the frame window.
struct Link {
    socket: WebSocket,
    stopping: watch::Receiver<bool>,
    send_stall: Duration,
    /// Frames sent, and the highest frame number a Pong has answered.
    sent: u64,
    answered: u64,
}

/// Why a session ends.
enum Gone {
    /// The server is stopping.
    Stopping,
    /// The client read nothing for the stall deadline.
    Stalled,
    /// The connection is closed or broken.
    Closed,
}

/// What the session waits for.
enum Event {
    Stopping,
    Idle,
    Reply(Option<Reply>),
    Frame(Option<Frame>),
    Message(Option<Result<Message, axum::Error>>),
}

/// Serve one connection until it closes, idles out or the server stops.
pub async fn serve(socket: WebSocket, context: Context) {
    let Context {
        arm,
        stopping,
        limits,
    } = context;
    let mut link = Link {
        socket,
        stopping,
        send_stall: limits.send_stall,
        sent: 0,
        answered: 0,
    };
    let mut s = Session::new(arm);
    let mut last_message = Instant::now();
    let gone = loop {
        let idle_at = last_message + limits.session_idle;
        let event = next_event(&mut link, &mut s, idle_at.into()).await;
        if matches!(
            event,
            Event::Message(Some(Ok(Message::Text(_) | Message::Binary(_))))
        ) {
            last_message = Instant::now();
        }
        if let Err(gone) = act(&mut link, &mut s, event, limits).await {
            break gone;
        }
    };
    match gone {
        Gone::Stopping => link.close(CLOSE_GOING_AWAY, "the server is stopping").await,
        Gone::Stalled => {
            link.close(CLOSE_STALLED, "the page read nothing for too long")
                .await
        }
        Gone::Closed => {}
    }
}

/// Wait for the next event. Frames wait while the window is full; the idle deadline only
/// counts while no simulation runs.
async fn next_event(link: &mut Link, s: &mut Session, idle_at: tokio::time::Instant) -> Event {
    let window_open = link.sent - link.answered < FRAME_WINDOW;
    let running = s.running;
    tokio::select! {
        biased;
        _ = crate::stopped(&mut link.stopping) => Event::Stopping,
        r = next_reply(&mut s.replies) => Event::Reply(r),
        f = next_frame(&mut s.frames), if window_open => Event::Frame(f),
        m = link.socket.recv() => Event::Message(m),
        _ = tokio::time::sleep_until(idle_at), if !running => Event::Idle,
    }
}

/// Act on one event; `Err` ends the session.
async fn act(link: &mut Link, s: &mut Session, event: Event, limits: Limits) -> Result<(), Gone> {
    match event {
        Event::Stopping => Err(Gone::Stopping),
        Event::Idle => {
            let reason = format!(
                "idle: no message for {} s and nothing running; the page reconnects on your next action",
                limits.session_idle.as_secs_f64()
            );
            link.close(CLOSE_IDLE, &reason).await;
            Err(Gone::Closed)
        }
        Event::Reply(Some(Reply::Message(m))) => link.send(m).await,
        Event::Reply(Some(Reply::End(messages))) => {
            s.stop();
            for m in messages {
                link.send(m).await?;
            }
            Ok(())
        }
        // The simulation thread is gone without an end (it failed to start): forget it.
        Event::Reply(None) | Event::Frame(None) => {
            let left = s.drain_replies();
            s.stop();
            for m in left {
                link.send(m).await?;
            }
            Ok(())
        }
        Event::Frame(Some(frame)) => {
            s.q = frame.q;
            s.running = frame.sim == SimStatus::Running;
            link.send_frame(frame.json.to_string()).await
        }
        Event::Message(m) => on_message(link, s, m).await,
    }
}

/// A client message: commands answered, Pongs counted, errors closed on.
async fn on_message(
    link: &mut Link,
    s: &mut Session,
    m: Option<Result<Message, axum::Error>>,
) -> Result<(), Gone> {
    match m {
        None | Some(Ok(Message::Close(_))) => Err(Gone::Closed),
        Some(Err(e)) => {
            if is_too_big(&e) {
                let reason =
                    format!("message too big: the lab takes up to {MAX_MESSAGE_BYTES} bytes");
                link.close(CLOSE_TOO_BIG, &reason).await;
            }
            Err(Gone::Closed)
        }
        Some(Ok(Message::Text(t))) => {
            for reply in s.handle(t.as_str()).await {
                link.send(reply).await?;
            }
            Ok(())
        }
        Some(Ok(Message::Binary(_))) => {
            let reply = if s.bucket.take() {
                error_json(
                    None,
                    "binary messages are not part of the protocol; send JSON text",
                )
            } else {
                error_json(None, "rate limit exceeded; message dropped")
            };
            link.send(reply).await
        }
        Some(Ok(Message::Pong(payload))) => {
            if let Ok(n) = <[u8; 8]>::try_from(payload.as_ref()) {
                let n = u64::from_be_bytes(n);
                if n <= link.sent {
                    link.answered = link.answered.max(n);
                }
            }
            Ok(())
        }
        Some(Ok(Message::Ping(_))) => Ok(()), // answered by the WebSocket layer
    }
}

/// Whether a receive error is a message or frame over the size limit (tungstenite's
/// capacity errors; axum passes them on as text only).
fn is_too_big(e: &axum::Error) -> bool {
    let text = e.to_string();
    ["too long", "too big", "Space limit", "capacity"]
        .iter()
        .any(|w| text.contains(w))
}

impl Link {
    /// Send, unless the server stops or the client reads nothing for the stall deadline.
    async fn send(&mut self, text: String) -> Result<(), Gone> {
        let message = Message::Text(Utf8Bytes::from(text));
        tokio::select! {
            r = self.socket.send(message) => r.map_err(|_| Gone::Closed),
            _ = crate::stopped(&mut self.stopping) => Err(Gone::Stopping),
            _ = tokio::time::sleep(self.send_stall) => Err(Gone::Stalled),
        }
    }

    /// Send a stream frame and the Ping that counts it, in one write.
    async fn send_frame(&mut self, text: String) -> Result<(), Gone> {
        self.sent += 1;
        let ping = Message::Ping(self.sent.to_be_bytes().to_vec().into());
        let socket = &mut self.socket;
        let both = async move {
            socket.feed(Message::Text(Utf8Bytes::from(text))).await?;
            socket.send(ping).await
        };
        tokio::select! {
            r = both => r.map_err(|_| Gone::Closed),
            _ = crate::stopped(&mut self.stopping) => Err(Gone::Stopping),
            _ = tokio::time::sleep(self.send_stall) => Err(Gone::Stalled),
        }
    }

    /// A close frame with `code` and `reason` (at most 123 bytes), if it goes out within
    /// 100 ms, then the client's answering close, for another 100 ms at most (a clean close
    /// handshake, so the client is not reset while it answers); dropped after either way.
    async fn close(&mut self, code: u16, reason: &str) {
        let mut end = reason.len().min(123);
        while !reason.is_char_boundary(end) {
            end -= 1;
        }
        let frame = CloseFrame {
            code,
            reason: Utf8Bytes::from(reason[..end].to_string()),
        };
        let sent = tokio::time::timeout(
            Duration::from_millis(100),
            self.socket.send(Message::Close(Some(frame))),
        )
        .await;
        if matches!(sent, Ok(Ok(()))) {
            let answer = async {
                while let Some(Ok(m)) = self.socket.recv().await {
                    if matches!(m, Message::Close(_)) {
                        break;
                    }
                }
            };
            let _ = tokio::time::timeout(Duration::from_millis(100), answer).await;
        }
    }
}

/// The next reply of the live simulation (`None` once its thread is gone); pending forever
/// without one.
async fn next_reply(replies: &mut Option<mpsc::Receiver<Reply>>) -> Option<Reply> {
    match replies {
        Some(r) => r.recv().await,
        None => std::future::pending().await,
    }
}

/// The newest frame of the live simulation, `None` once its thread has ended; pending
/// forever without a simulation.
async fn next_frame(frames: &mut Option<watch::Receiver<Option<Frame>>>) -> Option<Frame> {
    match frames {
        Some(f) => match f.changed().await {
            Ok(()) => f.borrow_and_update().clone(),
            Err(_) => None,
        },
        None => std::future::pending().await,
    }
}

impl Session {
    /// Answer one text message: the replies, in order.
    async fn handle(&mut self, text: &str) -> Vec<String> {
        if !self.bucket.take() {
            let (id, _) = protocol::parse(text);
            return vec![error_json(id, "rate limit exceeded; message dropped")];
        }
        let (id, cmd) = protocol::parse(text);
        match cmd {
            Err(e) => vec![error_json(id, e)],
            Ok(c) => self.command(c, id).await,
        }
    }

    /// `describe` parses the scenario, and a `tvlqr` or `mpc` scenario plans as it is read
    /// (seconds for a long plan): on the blocking pool, so that the runtime's few worker
    /// threads keep serving every other session meanwhile.
    async fn describe(&self, scenario: String, id: Option<Value>) -> String {
        let arm = self.arm.clone();
        let asked = id.clone();
        tokio::task::spawn_blocking(move || crate::describe::describe(&scenario, &arm, asked))
            .await
            .unwrap_or_else(|_| error_json(id, "describe failed inside the server; try again"))
    }

    fn new(arm: Arm) -> Session {
        Session {
            arm,
            q: START_POSE,
            speed: 1.0,
            live: None,
            frames: None,
            replies: None,
            running: false,
            bucket: Bucket {
                tokens: RATE_BURST,
                last: Instant::now(),
            },
        }
    }

    /// What the live simulation left in its channel.
    fn drain_replies(&mut self) -> Vec<String> {
        let mut left = Vec::new();
        if let Some(r) = self.replies.as_mut() {
            while let Ok(m) = r.try_recv() {
                match m {
                    Reply::Message(m) => left.push(m),
                    Reply::End(ms) => left.extend(ms),
                }
            }
        }
        left
    }

    fn rest(&self, id: Option<Value>) -> String {
        StateMsg::at_rest(&self.arm, self.q, self.speed)
            .with_id(id)
            .to_json()
    }

    /// Stop the live simulation, if any, and drop its channels so no stale frame arrives;
    /// the pose is the newest frame's (also one the window held back).
    fn stop(&mut self) {
        if let Some(Some(f)) = self.frames.as_ref().map(|f| f.borrow().clone()) {
            self.q = f.q;
        }
        self.live = None;
        self.frames = None;
        self.replies = None;
        self.running = false;
    }

    async fn command(&mut self, c: Command, id: Option<Value>) -> Vec<String> {
        match c {
            Command::Arm { toml } => match crate::inputs::arm(&toml) {
                Ok(arm) => {
                    self.stop();
                    self.arm = arm;
                    let held = ArmMsg {
                        kind: "arm",
                        id: id.clone(),
                        arm: crate::arm_json(&self.arm),
                    };
                    vec![self.rest(id), to_json(&held)]
                }
                Err(e) => vec![error_json(id, e)],
            },
            Command::Pose { q } => {
                self.stop();
                self.q = q;
                vec![self.rest(id)]
            }
            Command::Tip { target, branch } => self.tip(target, branch, id),
            Command::Statics { q, force, width } => vec![self.statics(q, force, width, id)],
            Command::Run { scenario } => {
                self.stop();
                let (ftx, frx) = watch::channel(None);
                let (rtx, rrx) = mpsc::channel(64);
                match Live::start(scenario, self.arm.clone(), self.speed, id.clone(), ftx, rtx) {
                    Ok(live) => {
                        self.live = Some(live);
                        self.frames = Some(frx);
                        self.replies = Some(rrx);
                        self.running = true;
                        vec![]
                    }
                    Err(e) => vec![error_json(id, format!("cannot start a simulation: {e}"))],
                }
            }
            Command::Describe { scenario } => vec![self.describe(scenario, id).await],
            Command::Speed { factor } => {
                self.speed = factor;
                match &self.live {
                    Some(_) => self.forward(SimCommand::Speed(factor, id.clone()), id),
                    None => vec![self.rest(id)],
                }
            }
            Command::Pause => self.forward(SimCommand::Pause(id.clone()), id),
            Command::Resume => self.forward(SimCommand::Resume(id.clone()), id),
            Command::Step => self.forward(SimCommand::Step(id.clone()), id),
            Command::Push { force } => self.forward(SimCommand::Push(force, id.clone()), id),
            Command::Release => self.forward(SimCommand::Push([0.0, 0.0], id.clone()), id),
        }
    }

    fn forward(&self, c: SimCommand, id: Option<Value>) -> Vec<String> {
        let Some(l) = &self.live else {
            return vec![error_json(id, "no simulation is running; send run first")];
        };
        match l.send(c) {
            Ok(()) => vec![],
            Err(SendError::Busy) => vec![error_json(id, "the simulation is busy; retry")],
            Err(SendError::Ended) => vec![error_json(
                id,
                "the simulation has ended; send run to start another",
            )],
        }
    }

    fn tip(&mut self, target: Vec2, branch: BranchChoice, id: Option<Value>) -> Vec<String> {
        let all = match ik_all(&self.arm, target) {
            Ok(a) => a,
            Err(e) => return vec![error_json(id, e.to_string())],
        };
        let chosen = match branch {
            BranchChoice::Near => ik_near(&self.arm, target, self.q).map(|s| (s.branch, s.q)),
            BranchChoice::Up => {
                ik(&self.arm, target, ElbowBranch::Up).map(|q| (ElbowBranch::Up, q))
            }
            BranchChoice::Down => {
                ik(&self.arm, target, ElbowBranch::Down).map(|q| (ElbowBranch::Down, q))
            }
        };
        let (b, q) = match chosen {
            Ok(c) => c,
            Err(e) => return vec![error_json(id, e.to_string())],
        };
        // On the boundary there is one solution, which counts as `up`.
        let chosen_name = if all.as_slice().len() == 1 {
            all.as_slice()[0].branch.name()
        } else {
            b.name()
        };
        self.stop();
        self.q = q;
        let ikmsg = IkMsg {
            kind: "ik",
            id: id.clone(),
            target,
            solutions: all
                .as_slice()
                .iter()
                .map(|s| IkEntry {
                    branch: s.branch.name(),
                    q: s.q,
                    elbow: elbow_position(&self.arm, s.q),
                })
                .collect(),
            chosen: chosen_name,
        };
        vec![to_json(&ikmsg), self.rest(id)]
    }

    fn statics(&self, q: Vec2, force: Vec2, width: Option<f64>, id: Option<Value>) -> String {
        let arm = &self.arm;
        let parts = joint_torques(arm, q, force, false).and_then(|tau| {
            let total = joint_torques(arm, q, force, true)?;
            let gravity = elbow::dynamics::gravity(arm, q);
            let mut bodies = fbd::free_bodies(arm, q, force)?;
            without_passive_torques(arm, &mut bodies);
            Ok((tau, gravity, total, bodies))
        });
        let (tau, gravity, total, bodies) = match parts {
            Ok(p) => p,
            Err(e) => return error_json(id, e.to_string()),
        };
        let (lo, hi) = protocol::FBD_WIDTH;
        // `elbow draw fbd`'s 1100 × 640 px, or as wide as asked, in the same proportion.
        let w = width.unwrap_or(1100.0).clamp(lo, hi);
        let svg = render(Format::Svg, w as u32, (w * 640.0 / 1100.0) as u32, &|c| {
            fbd::draw_fbd(c, arm, q, force, &bodies)
        })
        .map(|b| String::from_utf8_lossy(&b).into_owned())
        .unwrap_or_default();
        to_json(&StaticsMsg {
            kind: "statics",
            id,
            tau,
            gravity,
            total,
            fbd_svg: svg,
        })
    }
}

/// A passive joint has no motor: its free bodies carry no joint torque there (the diagram
/// then shows the pose is not held, instead of a holding torque nothing supplies).
fn without_passive_torques(arm: &Arm, bodies: &mut [fbd::LinkBody; 2]) {
    let [shoulder, elbow] = arm.actuated();
    for body in bodies.iter_mut() {
        for t in &mut body.torques {
            let at_shoulder = t.name == "τ1";
            let at_elbow = t.name == "τ2" || t.name == "-τ2";
            if (at_shoulder && !shoulder) || (at_elbow && !elbow) {
                t.torque = 0.0;
                t.name = format!("{} (passive)", t.name);
            }
        }
    }
}
