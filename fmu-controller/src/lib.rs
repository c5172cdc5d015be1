//! Die cushion pressure controllers.
