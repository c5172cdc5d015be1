pub mod plant_loop;
pub mod scenarios;
pub mod tuned;
