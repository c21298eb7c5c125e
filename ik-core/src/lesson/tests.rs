//! The lesson reader and checker, and the shipped lessons.
