//! One WebSocket connection's session: its arm, pose, speed and live simulation.
//! Sessions share nothing.

use crate::live::{Frame, Live, SendError, SimCommand};
use crate::protocol::{
    self, error_json, to_json, BranchChoice, Command, IkEntry, IkMsg, StateMsg, StaticsMsg,
};
use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket};
use elbow::kinematics::elbow_position;
use elbow::statics::joint_torques;
use elbow::{ik, ik_all, ik_near, Arm, ElbowBranch, Vec2};
use elbow_draw::{fbd, render, Format};
use serde_json::Value;
use std::time::Instant;
use tokio::sync::{mpsc, watch};

/// Largest message accepted (bytes); a larger one closes the connection with code 1009.
pub const MAX_MESSAGE_BYTES: usize = 256 * 1024;
/// Sustained commands per second a session may send.
pub const RATE_PER_SECOND: f64 = 200.0;
/// Burst of commands allowed above the sustained rate.
pub const RATE_BURST: f64 = 400.0;
/// The pose a session starts in (rad): link 1 along +x, link 2 up.
pub const START_POSE: Vec2 = [0.0, std::f64::consts::FRAC_PI_2];

/// Close codes (RFC 6455).
const CLOSE_GOING_AWAY: u16 = 1001;
const CLOSE_TOO_BIG: u16 = 1009;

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

struct Session {
    arm: Arm,
    q: Vec2,
    speed: f64,
    live: Option<Live>,
    /// The live simulation's newest frame.
    frames: Option<watch::Receiver<Option<Frame>>>,
    /// The live simulation's replies.
    replies: Option<mpsc::Receiver<String>>,
    bucket: Bucket,
}

/// Serve one connection until it closes or the server stops.
pub async fn serve(mut socket: WebSocket, arm: Arm, mut shutdown: watch::Receiver<bool>) {
    let mut s = Session {
        arm,
        q: START_POSE,
        speed: 1.0,
        live: None,
        frames: None,
        replies: None,
        bucket: Bucket {
            tokens: RATE_BURST,
            last: Instant::now(),
        },
    };
    loop {
        let out: Option<String> = tokio::select! {
            biased;
            _ = shutdown.changed() => {
                close(&mut socket, CLOSE_GOING_AWAY, "the server is stopping").await;
                return;
            }
            r = next_reply(&mut s.replies) => r,
            f = next_frame(&mut s.frames) => match f {
                Some(frame) => {
                    s.q = frame.q;
                    Some(frame.json.to_string())
                }
                None => {
                    // The simulation thread has ended: deliver what it left, then forget it.
                    let mut left = Vec::new();
                    if let Some(r) = s.replies.as_mut() {
                        while let Ok(m) = r.try_recv() {
                            left.push(m);
                        }
                    }
                    s.stop();
                    for r in left {
                        if send(&mut socket, r).await.is_err() {
                            return;
                        }
                    }
                    None
                }
            },
            m = socket.recv() => match m {
                None | Some(Ok(Message::Close(_))) => return,
                Some(Err(e)) => {
                    let text = e.to_string();
                    if text.contains("too long") || text.contains("too big") || text.contains("Space limit") {
                        close(&mut socket, CLOSE_TOO_BIG, "message too big").await;
                    }
                    return;
                }
                Some(Ok(Message::Text(t))) => {
                    for reply in s.handle(t.as_str()) {
                        if send(&mut socket, reply).await.is_err() {
                            return;
                        }
                    }
                    None
                }
                Some(Ok(Message::Binary(_))) => Some(if s.bucket.take() {
                    error_json(None, "binary messages are not part of the protocol; send JSON text")
                } else {
                    error_json(None, "rate limit exceeded; message dropped")
                }),
                Some(Ok(_)) => None, // ping/pong: answered by the WebSocket layer
            },
        };
        if let Some(text) = out {
            if send(&mut socket, text).await.is_err() {
                return;
            }
        }
    }
}

async fn send(socket: &mut WebSocket, text: String) -> Result<(), axum::Error> {
    socket.send(Message::Text(Utf8Bytes::from(text))).await
}

async fn close(socket: &mut WebSocket, code: u16, reason: &'static str) {
    let _ = socket
        .send(Message::Close(Some(CloseFrame {
            code,
            reason: Utf8Bytes::from_static(reason),
        })))
        .await;
}

/// The next reply of the live simulation; pending forever without one.
async fn next_reply(replies: &mut Option<mpsc::Receiver<String>>) -> Option<String> {
    match replies {
        Some(r) => match r.recv().await {
            Some(r) => Some(r),
            None => std::future::pending().await,
        },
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
    fn handle(&mut self, text: &str) -> Vec<String> {
        if !self.bucket.take() {
            let (id, _) = protocol::parse(text);
            return vec![error_json(id, "rate limit exceeded; message dropped")];
        }
        let (id, cmd) = protocol::parse(text);
        match cmd {
            Err(e) => vec![error_json(id, e)],
            Ok(c) => self.command(c, id),
        }
    }

    fn rest(&self, id: Option<Value>) -> String {
        StateMsg::at_rest(&self.arm, self.q, self.speed)
            .with_id(id)
            .to_json()
    }

    /// Stop the live simulation, if any, and drop its channels so no stale frame arrives.
    fn stop(&mut self) {
        self.live = None;
        self.frames = None;
        self.replies = None;
    }

    fn command(&mut self, c: Command, id: Option<Value>) -> Vec<String> {
        match c {
            Command::Arm { toml } => match crate::inputs::arm(&toml) {
                Ok(arm) => {
                    self.stop();
                    self.arm = arm;
                    vec![self.rest(id)]
                }
                Err(e) => vec![error_json(id, e)],
            },
            Command::Pose { q } => {
                self.stop();
                self.q = q;
                vec![self.rest(id)]
            }
            Command::Tip { target, branch } => self.tip(target, branch, id),
            Command::Statics { q, force } => vec![self.statics(q, force, id)],
            Command::Run { scenario } => {
                self.stop();
                let (ftx, frx) = watch::channel(None);
                let (rtx, rrx) = mpsc::channel(64);
                match Live::start(scenario, self.arm.clone(), self.speed, id.clone(), ftx, rtx) {
                    Ok(live) => {
                        self.live = Some(live);
                        self.frames = Some(frx);
                        self.replies = Some(rrx);
                        vec![]
                    }
                    Err(e) => vec![error_json(id, format!("cannot start a simulation: {e}"))],
                }
            }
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

    fn statics(&self, q: Vec2, force: Vec2, id: Option<Value>) -> String {
        let arm = &self.arm;
        let parts = joint_torques(arm, q, force, false).and_then(|tau| {
            let total = joint_torques(arm, q, force, true)?;
            let gravity = elbow::dynamics::gravity(arm, q);
            let bodies = fbd::free_bodies(arm, q, force)?;
            Ok((tau, gravity, total, bodies))
        });
        let (tau, gravity, total, bodies) = match parts {
            Ok(p) => p,
            Err(e) => return error_json(id, e.to_string()),
        };
        let svg = render(Format::Svg, 1100, 640, &|c| {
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
