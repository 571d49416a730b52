//! Removing what a run leaves in /dev/shm and iceoryx2's folders (see
//! [`crowdtrack_shared::transport::remove_run_files`]).

pub use crowdtrack_shared::transport::remove_run_files;
