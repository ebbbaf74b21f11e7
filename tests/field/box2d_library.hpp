#pragma once
// For the tests of omniteam's replacements of Box2D functions (field/detail/box2d_*.cpp):
// the library's own definition of a symbol, and the one the program's code reaches.

#include <dlfcn.h>

namespace omni::field::testing {

/// The definition in libbox2d.so.2.4.1 itself (already loaded by the test), or null.
inline void* box2d_library_symbol(const char* mangled_name) {
  void* library = dlopen("libbox2d.so.2.4.1", RTLD_NOW | RTLD_NOLOAD);
  return library == nullptr ? nullptr : dlsym(library, mangled_name);
}

/// The definition the dynamic loader binds the name to: the program's, where it has one.
inline void* bound_symbol(const char* mangled_name) { return dlsym(RTLD_DEFAULT, mangled_name); }

}  // namespace omni::field::testing
