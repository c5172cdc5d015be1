pub mod plant_loop;
pub mod scenarios;
