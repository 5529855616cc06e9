//! Example: a user-written adaptation law.
