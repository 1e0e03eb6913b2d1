// Instantiates the controller for the scalars the firmware ships (float on the Cortex-M4F, Q16 on
// FPU-less parts), so every build, the cross build included, compiles both.
#include "control/joint_controller.hpp"

namespace tjc::control {
template class JointController<float>;
template class JointController<Q16>;
}  // namespace tjc::control
