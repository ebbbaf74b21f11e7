#pragma once
// omniteam's own b2Body::SynchronizeFixtures (field/detail/box2d_synchronize.cpp): Box2D's
// broad-phase update after a step, with what the step before worked out remembered — the
// same bits, one sine and cosine and half the bounding boxes fewer.

#include <cstdint>

namespace omni::field::detail {

/// Referenced by World::create, so the object with the replacement is always linked in
/// (Box2D's own code reaches it through the library's procedure linkage table, which the
/// dynamic loader binds to the program's definition). False if the library's own definition,
/// which runs outside omniteam's steps, cannot be found in libbox2d.so.2.4.1.
bool box2d_synchronize_replaced();

/// A number no other world of this process has had (World::create takes one).
std::uint64_t new_box2d_world_serial();

/// While one lives, the b2World::Step on this thread is that of omniteam's world `serial`:
/// its fixtures' shapes never change after creation, so a fixture's bound at a transform
/// may be remembered from one step to the next. Outside such a scope the library's own
/// definition runs.
class Box2dStepScope {
 public:
  explicit Box2dStepScope(std::uint64_t serial);
  ~Box2dStepScope();
  Box2dStepScope(const Box2dStepScope&) = delete;
  Box2dStepScope& operator=(const Box2dStepScope&) = delete;

 private:
  std::uint64_t previous_;
};

/// How often, on this thread, a step took a body's rotation and a fixture's bound from the
/// memo instead of working them out (the test that the memo is used at all reads them).
struct Box2dRecalls {
  std::uint64_t rotations = 0;
  std::uint64_t bounds = 0;
};
Box2dRecalls box2d_recalls();

/// Off: every call goes to the library's own definition, untouched, as outside a step scope
/// (the test that compares the two runs a world each way). On by default; per thread.
void remember_box2d_bounds(bool on);

}  // namespace omni::field::detail
