#pragma once
/// Umbrella header: every public part of roel — the generic loop and learners (<roel/poet.hpp>),
/// the environments (BipedalWalker with POET's terrain encoding, Pendulum, PointMass), rendering
/// (its Cairo parts need roel::cairo) and the paper's ROEL and OriginalPOET instantiations.
#include "roel/envs/bipedal_walker.hpp"
#include "roel/envs/pendulum.hpp"
#include "roel/envs/point_mass.hpp"
#include "roel/envs/terrain_encoding.hpp"
#include "roel/envs/terrain_generation.hpp"
#include "roel/paper.hpp"
#include "roel/poet.hpp"
#include "roel/render.hpp"
