#pragma once
// omniteam's own b2Timer (field/detail/box2d_timer.cpp): Box2D's profile clock, stopped.

namespace omni::field::detail {

/// Referenced by World::create, so the object with the replacement timer is always linked
/// in (nothing else names it: Box2D's own calls resolve at load time). Returns true.
bool box2d_timer_replaced();

}  // namespace omni::field::detail
