//! `crowdtrack bench`: measuring tools.

pub mod transport;
