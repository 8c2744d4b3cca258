//! Verification checks.
