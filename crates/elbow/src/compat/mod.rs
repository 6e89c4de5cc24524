//! Other libraries' versions of the two-link arm, reproduced to the last bit, so that
//! results can be compared with theirs (and their users can switch without a change).
//!
//! - [`gymnasium`]: Gymnasium's `Acrobot-v1` step in its own operation order.

pub mod gymnasium;
