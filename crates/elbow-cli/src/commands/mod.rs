//! One file per subcommand: its arguments and what it prints.

pub mod bench;
pub mod draw;
pub mod dynamics;
pub mod export;
pub mod fk;
pub mod ik;
pub mod info;
pub mod jacobian;
#[cfg(feature = "lab")]
pub mod lab;
pub mod lqr;
pub mod plan;
pub mod score;
pub mod simulate;
pub mod statics;
pub mod sweep;
