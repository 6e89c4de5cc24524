//! One live simulation: a thread that owns it, steps it in real time (times the speed) and
//! publishes the latest state.
//!
//! The thread parses the scenario and steps the library's `Simulation`, off the async
//! runtime, so a heavy run never delays another session's I/O. It publishes each frame into
//! a `watch` channel, which holds only the newest: a slow client skips frames instead of
//! queueing them. Replies to commands (with their id) and errors go through a small bounded
//! channel, and so does the end of a run ([`Reply::End`]): its last `state`, once, then an
//! `error` with the run's id if it failed; nothing follows.

use crate::protocol::{error_json, SimStatus, StateMsg};
use elbow::sim::{Outcome, Simulation};
use elbow::{Arm, Vec2};
use serde_json::Value;
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, watch};

/// Frames published per wall second while running.
pub const FRAME_RATE: f64 = 100.0;
/// At most this many integrator steps per frame; a run that needs more (a huge speed with a
/// small dt) falls behind real time instead of starving the machine.
pub const MAX_STEPS_PER_FRAME: u64 = 20_000;

/// The newest frame: its JSON text and the pose it shows.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The `state` message.
    pub json: Arc<str>,
    /// Joint angles shown (rad).
    pub q: Vec2,
    /// What the simulation was doing.
    pub sim: SimStatus,
}

/// What the simulation thread says besides frames.
#[derive(Debug)]
pub enum Reply {
    /// A reply to a command (with its id), or an error.
    Message(String),
    /// The run is over: these messages, in order (the last `state`, then an `error` if it
    /// failed), and no frame after them.
    End(Vec<String>),
}

/// A command for the simulation thread, with the id to echo.
#[derive(Debug)]
pub enum SimCommand {
    /// Pause.
    Pause(Option<Value>),
    /// Resume.
    Resume(Option<Value>),
    /// One frame's worth of simulated time, then stay paused.
    Step(Option<Value>),
    /// Hold a force on the tip (N).
    Push(Vec2, Option<Value>),
    /// A new speed factor.
    Speed(f64, Option<Value>),
}

/// The session's side of a live simulation. Dropping it stops the thread.
pub struct Live {
    commands: SyncSender<SimCommand>,
}

/// Why a command could not be handed over.
pub enum SendError {
    /// The simulation has ended (completed or failed).
    Ended,
    /// Too many commands are waiting.
    Busy,
}

impl Live {
    /// Start a thread that parses `scenario` and runs it. `arm` is the session's arm,
    /// used when the scenario names none.
    pub fn start(
        scenario: String,
        arm: Arm,
        speed: f64,
        id: Option<Value>,
        frames: watch::Sender<Option<Frame>>,
        replies: mpsc::Sender<Reply>,
    ) -> std::io::Result<Live> {
        let (tx, rx) = sync_channel(32);
        std::thread::Builder::new()
            .name("elbow-lab-sim".into())
            .spawn(move || {
                let setup = match crate::inputs::scenario(&scenario, &arm) {
                    Ok(s) => s,
                    Err(e) => {
                        let _ = replies.try_send(Reply::Message(error_json(id, e)));
                        return;
                    }
                };
                let sim = match Simulation::new(setup) {
                    Ok(s) => s,
                    Err(e) => {
                        let _ = replies.try_send(Reply::Message(error_json(id, e.to_string())));
                        return;
                    }
                };
                Runner {
                    sim,
                    speed,
                    paused: false,
                    frames,
                    replies,
                    run_id: id,
                }
                .run(rx);
            })?;
        Ok(Live { commands: tx })
    }

    /// Hand a command to the thread.
    pub fn send(&self, c: SimCommand) -> Result<(), SendError> {
        self.commands.try_send(c).map_err(|e| match e {
            TrySendError::Full(_) => SendError::Busy,
            TrySendError::Disconnected(_) => SendError::Ended,
        })
    }
}

struct Runner {
    sim: Simulation<'static>,
    speed: f64,
    paused: bool,
    frames: watch::Sender<Option<Frame>>,
    replies: mpsc::Sender<Reply>,
    /// The id of the `run` command: its end's `error` carries it.
    run_id: Option<Value>,
}

impl Runner {
    fn status(&self) -> SimStatus {
        match self.sim.outcome() {
            None if self.paused => SimStatus::Paused,
            None => SimStatus::Running,
            Some(Outcome::Completed) => SimStatus::Completed,
            Some(_) => SimStatus::Failed,
        }
    }

    fn message(&self, id: Option<Value>) -> (String, Vec2) {
        let s = self.sim.sample();
        let msg = StateMsg::new(
            self.sim.arm(),
            s.t,
            s.state,
            s.tau,
            s.contact_force,
            self.sim.tip_force(),
            self.status(),
            self.speed,
        )
        .with_work(s.work)
        .with_id(id);
        (msg.to_json(), s.state.q)
    }

    fn publish(&self) {
        let (json, q) = self.message(None);
        self.frames.send_replace(Some(Frame {
            json: json.into(),
            q,
            sim: self.status(),
        }));
    }

    /// A reply with the command's id, through the bounded channel (dropped if it is full:
    /// the client is not reading, and the stream frame carries the same state), and the same
    /// state as the newest stream frame, without the id (stream frames carry none, so a
    /// client sees each reply once).
    fn reply(&self, id: Option<Value>) {
        let with_id = id.is_some();
        let (json, q) = self.message(id);
        let _ = self.replies.try_send(Reply::Message(json.clone()));
        let json = if with_id { self.message(None).0 } else { json };
        self.frames.send_replace(Some(Frame {
            json: json.into(),
            q,
            sim: self.status(),
        }));
    }

    /// Advance to simulated time `target`, at most [`MAX_STEPS_PER_FRAME`] steps.
    fn advance_to(&mut self, target: f64) -> bool {
        let mut n = 0;
        while self.sim.outcome().is_none() && self.sim.time() < target - 1e-12 {
            self.sim.step();
            n += 1;
            if n >= MAX_STEPS_PER_FRAME {
                return false;
            }
        }
        true
    }

    fn run(mut self, rx: Receiver<SimCommand>) {
        let period = Duration::from_secs_f64(1.0 / FRAME_RATE);
        self.reply(self.run_id.clone());
        let mut anchor = (Instant::now(), self.sim.time());
        let mut next = Instant::now() + period;
        loop {
            let wait = if self.paused {
                Duration::from_secs(3600)
            } else {
                next.saturating_duration_since(Instant::now())
            };
            match rx.recv_timeout(wait) {
                Ok(c) => {
                    self.command(c);
                    anchor = (Instant::now(), self.sim.time());
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return,
            }
            if self.sim.outcome().is_some() {
                return self.finish();
            }
            let now = Instant::now();
            if self.paused || now < next {
                continue;
            }
            let target = anchor.1 + self.speed * now.duration_since(anchor.0).as_secs_f64();
            if !self.advance_to(target) {
                // Behind real time: re-anchor so the run does not try to catch up forever.
                anchor = (now, self.sim.time());
            }
            // The end is sent once, by `finish`, not as a frame as well.
            if self.sim.outcome().is_some() {
                return self.finish();
            }
            self.publish();
            next += period;
            if next < now {
                next = now + period;
            }
        }
    }

    fn command(&mut self, c: SimCommand) {
        match c {
            SimCommand::Pause(id) => {
                self.paused = true;
                self.reply(id);
            }
            SimCommand::Resume(id) => {
                self.paused = false;
                self.reply(id);
            }
            SimCommand::Step(id) => {
                self.paused = true;
                let span = (self.speed / 60.0).max(self.sim.config().dt);
                let target = self.sim.time() + span;
                self.advance_to(target);
                self.reply(id);
            }
            SimCommand::Push(f, id) => {
                // The session checked that `f` is finite, the only way this can fail.
                let _ = self.sim.apply_tip_force(f);
                self.reply(id);
            }
            SimCommand::Speed(s, id) => {
                self.speed = s;
                self.reply(id);
            }
        }
    }

    /// The last `state`, then an `error` with the run's id if the run failed; waits for room
    /// in the channel (the end must not be lost), and none of it goes through the frames.
    fn finish(self) {
        let mut end = vec![self.message(None).0];
        match self.sim.outcome() {
            Some(Outcome::Completed) | None => {}
            Some(o) => end.push(error_json(self.run_id.clone(), o.to_string())),
        }
        let _ = self.replies.blocking_send(Reply::End(end));
    }
}
