//! Robot arms: the `Arm` trait, kinematics, safety limits, the simulated arm and the Elite EC
//! client and emulator.
