//! Bulk test protocols on the native solver.
