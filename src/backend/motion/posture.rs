//! Choosing one arm configuration for a whole plan, before the first move:
//! the planner's data and search live with the kinematics
//! (`crate::geometry::posture`, so the file exporters can use them too);
//! this module is their place in the motion planner.

pub use crate::geometry::posture::{
    COMFORT_DEG, Chain, MIN_MARGIN_DEG, PostureError, PosturePlan, best_solution, plan_posture,
    plan_posture_in_place, plan_posture_keeping, solution_in,
};
