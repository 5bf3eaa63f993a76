//! Reader (in progress).
