//! Joint stops as the report sees them: each arrival of a joint at one of its limits, for any
//! physics engine that enforces the limits.

use crate::plant::JointStopHit;
use touchfit::math::{Joints, DOF};

/// Below this distance from a stop (rad) a joint counts as arriving at it ...
const STOP_CONTACT_RAD: f64 = 1e-5;
/// ... and it leaves the stop once farther than this, so that resting on a stop counts once.
const STOP_RELEASE_RAD: f64 = 1e-3;

/// Records joints arriving at their stops, with hysteresis: a joint resting on a stop counts
/// once, and again only after it has left the stop by 1 mrad.
#[derive(Debug, Clone, PartialEq)]
pub struct StopRecorder {
    min: Joints,
    max: Joints,
    /// Whether each joint is at its lower (false) or upper (true) stop.
    at_stop: [Option<bool>; DOF],
    hits: Vec<JointStopHit>,
}

impl StopRecorder {
    /// A recorder for stops at `min` and `max` (rad), no joint at a stop yet.
    #[must_use]
    pub fn new(min: Joints, max: Joints) -> StopRecorder {
        StopRecorder {
            min,
            max,
            at_stop: [None; DOF],
            hits: Vec::new(),
        }
    }

    /// Looks at the true joints `q` at `time` (s) and records new arrivals.
    pub fn record(&mut self, time: f64, q: &Joints) {
        for i in 0..DOF {
            let (lo, hi) = (q[i] - self.min[i], self.max[i] - q[i]);
            match self.at_stop[i] {
                None => {
                    let upper = if hi < STOP_CONTACT_RAD {
                        Some(true)
                    } else if lo < STOP_CONTACT_RAD {
                        Some(false)
                    } else {
                        None
                    };
                    if let Some(upper) = upper {
                        self.at_stop[i] = Some(upper);
                        self.hits.push(JointStopHit {
                            joint: i + 1,
                            upper,
                            time,
                        });
                    }
                }
                Some(true) if hi > STOP_RELEASE_RAD => self.at_stop[i] = None,
                Some(false) if lo > STOP_RELEASE_RAD => self.at_stop[i] = None,
                Some(_) => {}
            }
        }
    }

    /// Every arrival so far, in order.
    #[must_use]
    pub fn hits(&self) -> &[JointStopHit] {
        &self.hits
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_arrival_counts_once_until_the_joint_leaves() {
        let mut r = StopRecorder::new(Joints::repeat(-1.0), Joints::repeat(1.0));
        let mut q = Joints::zeros();
        r.record(0.0, &q);
        assert!(r.hits().is_empty());
        q[2] = 1.0;
        r.record(0.1, &q);
        q[2] = 1.0 - 5e-4; // still within the release band
        r.record(0.2, &q);
        q[2] = 1.0;
        r.record(0.3, &q);
        assert_eq!(r.hits().len(), 1);
        q[2] = 0.5;
        r.record(0.4, &q);
        q[2] = 1.0;
        r.record(0.5, &q);
        q[4] = -1.0;
        r.record(0.6, &q);
        let h = r.hits();
        assert_eq!(h.len(), 3);
        assert_eq!((h[0].joint, h[0].upper, h[0].time), (3, true, 0.1));
        assert_eq!((h[1].joint, h[1].time), (3, 0.5));
        assert_eq!((h[2].joint, h[2].upper), (5, false));
    }
}
