// Registration of element factories. Each element file ends with
//   SPRUNG_ELEMENT_FACTORY(id, MakeFunction)
//   SPRUNG_ELEMENT_DECLARATION(id, DeclareFunction)
// and registry.cpp lists the id once in SPRUNG_ELEMENT_LIST. DeclareFunction
// returns the element's EffectDeclaration (sprung/effect_form.h): what it
// models, its keys, and its fit forms for diagnose.
#pragma once

#include <memory>

#include "sprung/effect_form.h"
#include "sprung/force_element.h"
#include "sprung/model.h"

#define SPRUNG_ELEMENT_FACTORY(id, fn)                                                   \
  std::unique_ptr<ForceElement> ElementFactory_##id(const CaseNode& node, int index,     \
                                                    const ElementBuildContext& ctx) {    \
    return fn(node, index, ctx);                                                         \
  }

#define SPRUNG_ELEMENT_DECLARATION(id, fn)                \
  const EffectDeclaration& ElementDeclaration_##id() {    \
    static const EffectDeclaration declaration = fn();    \
    return declaration;                                   \
  }
