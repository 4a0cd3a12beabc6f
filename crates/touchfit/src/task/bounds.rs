//! The ranges a task file's numbers must lie in, so that a typo or an extreme value is an
//! error naming the field rather than hours of simulation or an allocation that aborts the
//! process (`knot_angle = 1e-300` once asked for 10^300 knots).
//!
//! The bounds are generous for the Barrett WAM (reach about 1 m, payload about 4 kg) and for
//! the dissertation's experiments (Chapter 5: 3 cm/s, 2 mm knots); each says why.

/// Longest straight travel of one step, slide length, overshoot or penetration (m): twice
/// the WAM's reach, the diameter of everything the tool plate can get to.
pub const MAX_TRAVEL_M: f64 = 2.0;

/// Largest coordinate of a pose's translation or a feature's point (m): a robot cell.
pub const MAX_COORDINATE_M: f64 = 10.0;

/// Largest dimension of a part (radius, length, half extent; m).
pub const MAX_PART_SIZE_M: f64 = 5.0;

/// Heaviest held part (kg): far above the WAM's payload, low enough that gravity torques
/// stay finite and meaningful.
pub const MAX_HELD_MASS_KG: f64 = 100.0;

/// Range of `motion.max_linear_speed` (m/s). Below 1 mm/s a 2 m step lasts over half an
/// hour of simulated time; above 3 m/s is past what the WAM can do.
pub const LINEAR_SPEED_M_S: (f64, f64) = (1e-3, 3.0);

/// Range of `motion.max_angular_speed` and `motion.max_joint_speed` (rad/s).
pub const ANGULAR_SPEED_RAD_S: (f64, f64) = (1e-3, 10.0);

/// Range of `motion.knot_spacing` (m): 0.1 mm to 10 cm. At the lower end a step of
/// [`MAX_TRAVEL_M`] has exactly [`MAX_STEP_KNOTS`] knots.
pub const KNOT_SPACING_M: (f64, f64) = (MAX_TRAVEL_M / MAX_STEP_KNOTS as f64, 0.1);

/// Range of `motion.knot_angle` (rad): from a half turn in [`MAX_STEP_KNOTS`] knots
/// (1.6e-4 rad) to about 29 deg.
pub const KNOT_ANGLE_RAD: (f64, f64) = (std::f64::consts::PI / MAX_STEP_KNOTS as f64, 0.5);

/// Slowest Cartesian speed of a step, `max_linear_speed * speed_scale` (m/s): a step of
/// [`MAX_TRAVEL_M`] then lasts [`MAX_STEP_SECONDS`].
pub const MIN_STEP_LINEAR_SPEED_M_S: f64 = MAX_TRAVEL_M / MAX_STEP_SECONDS;

/// Slowest angular speed of a step, `max_angular_speed * speed_scale` (rad/s): a half turn
/// then lasts [`MAX_STEP_SECONDS`].
pub const MIN_STEP_ANGULAR_SPEED_RAD_S: f64 = std::f64::consts::PI / MAX_STEP_SECONDS;

/// Largest `motion.position_error_max_m` and `stop_error` (m): the Eq. 32 threshold.
pub const MAX_POSITION_ERROR_M: f64 = 0.5;

/// Smallest `speed_scale` of a step (the largest is 1).
pub const MIN_SPEED_SCALE: f64 = 0.01;

/// Largest `stop_force` (N).
pub const MAX_STOP_FORCE_N: f64 = 1e4;

/// Default `arm.table_clearance` (m): 3 cm between every link's outline and the table, a
/// margin for the arm's tracking error under load (millimetres to a centimetre at the elbow)
/// and for a kinematic calibration off by millimetres.
pub const DEFAULT_TABLE_CLEARANCE_M: f64 = 0.03;

/// Largest `arm.table_clearance` (m): half a metre keeps the elbow of an arm reaching down
/// to a table-height part out of reach of any plan; more than that is a typo.
pub const MAX_TABLE_CLEARANCE_M: f64 = 0.5;

/// Largest torque limit (N m): the WAM's shoulder motors give tens of N m.
pub const MAX_TORQUE_LIMIT_NM: f64 = 1e3;

/// Largest friction coefficient of `[truth]`.
pub const MAX_FRICTION: f64 = 10.0;

/// Largest encoder noise or resolution of `[truth]` (rad).
pub const MAX_ENCODER_RAD: f64 = 0.1;

/// Largest `goal.position_tolerance`, `goal.seat_height_tolerance` and
/// `goal.seat_depth_tolerance` (m).
pub const MAX_GOAL_POSITION_TOLERANCE_M: f64 = 1.0;

/// Largest gap or overlap between the table and the bottom of the static part at its
/// nominal and true poses (m): B stands on the table.
pub const TABLE_CONTACT_TOLERANCE_M: f64 = 1e-3;

/// Most Cartesian knots one planned step may have: 40 m of travel at the cradle's 2 mm
/// spacing. Checked before the knots are allocated.
pub const MAX_STEP_KNOTS: usize = 20_000;

/// Longest planned duration of one step at its speed limits (simulated s): ten minutes,
/// 300 000 control ticks of 2 ms.
pub const MAX_STEP_SECONDS: f64 = 600.0;

/// Largest task file (bytes): a task is a page of text; 16 MiB is room for thousands of
/// steps and scenarios.
pub const MAX_TASK_FILE_BYTES: u64 = 16 << 20;

/// Most steps in a task.
pub const MAX_STEPS: usize = 1_000;

/// Largest declared calibration or grasp uncertainty of a length (m): beyond a few
/// centimetres the model is not a calibration of the arm at all, and the linear propagation
/// of the ranges to the estimates would mean nothing.
pub const MAX_CALIBRATION_LENGTH_M: f64 = 0.05;

/// Largest declared calibration or grasp uncertainty of an angle (deg), for the same reason.
pub const MAX_CALIBRATION_ANGLE_DEG: f64 = 5.0;
