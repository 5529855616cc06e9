//! A mock robot backend and mock arm model for tests.
