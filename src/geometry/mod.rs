//! The geometry every other part stands on: the V+ location algebra, the
//! robot's kinematics, and the location-expression calculator.

pub mod expr;
pub mod kinematics;
pub mod location;
pub mod posture;

pub use kinematics::{Joints, KinematicsError, RobotModel};
pub use location::{FrameError, Location, Pose6};
pub use posture::{ArmConfig, Margin};
