pub mod plant_loop;
