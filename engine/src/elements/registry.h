// Registration of element factories. Each element file ends with
//   SPRUNG_ELEMENT_FACTORY(id, MakeFunction)
// and registry.cpp lists the id once in SPRUNG_ELEMENT_LIST.
#pragma once

#include <memory>

#include "sprung/force_element.h"
#include "sprung/model.h"

#define SPRUNG_ELEMENT_FACTORY(id, fn)                                                   \
  std::unique_ptr<ForceElement> ElementFactory_##id(const CaseNode& node, int index,     \
                                                    const ElementBuildContext& ctx) {    \
    return fn(node, index, ctx);                                                         \
  }
