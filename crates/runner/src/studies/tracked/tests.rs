//! The Tracked study's unit tests: field validation.

use super::*;
