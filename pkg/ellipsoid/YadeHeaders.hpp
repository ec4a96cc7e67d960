// Precompiled header of ellipack's YADE-facing translation units: the YADE headers
// they share (most of the ~50 s a YADE translation unit costs is parsing these).
#pragma once
#include <core/Body.hpp>
#include <core/Dispatching.hpp>
#include <core/Omega.hpp>
#include <core/Scene.hpp>
#include <lib/factory/ClassFactory.hpp>
