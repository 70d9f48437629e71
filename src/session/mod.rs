//! The live writing session: plan, control loop, tracker and arm tasks, safety states, recording.
