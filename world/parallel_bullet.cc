#include "world/parallel_bullet.h"

#include <cassert>

namespace flotilla::world {

namespace {

// Below these a range is not worth a thread's wake-up: a pair's GJK and a
// body's integration take a fraction of a microsecond.
constexpr int kMinPairs = 64;
constexpr int kMinBodies = 128;

// Which dispatcher's parallel loop this thread is in, and its range there;
// set and cleared around each range.
struct BatchSlot {
  const ParallelDispatcher* owner = nullptr;
  int range = -1;
};
thread_local BatchSlot tl_batch;

}  // namespace

ParallelDispatcher::ParallelDispatcher(btCollisionConfiguration* config, WorkerPool& pool)
    : btCollisionDispatcher(config), pool_(pool) {}

int ParallelDispatcher::BatchRange() const {
  assert(tl_batch.owner == this);
  return tl_batch.range;
}

// As the default near callback does for a pair met for the first time, in
// the pairs' order: the algorithms come from a pool that is not
// thread-safe, and making one touches no contact.
void ParallelDispatcher::FindAlgorithms(btBroadphasePair* pairs, int n) {
  for (int i = 0; i < n; ++i) {
    btBroadphasePair& p = pairs[i];
    if (p.m_algorithm) continue;
    auto* a = static_cast<btCollisionObject*>(p.m_pProxy0->m_clientObject);
    auto* b = static_cast<btCollisionObject*>(p.m_pProxy1->m_clientObject);
    if (!needsCollision(a, b)) continue;
    btCollisionObjectWrapper wa(nullptr, a->getCollisionShape(), a, a->getWorldTransform(), -1, -1);
    btCollisionObjectWrapper wb(nullptr, b->getCollisionShape(), b, b->getWorldTransform(), -1, -1);
    p.m_algorithm = findAlgorithm(&wa, &wb, nullptr, BT_CONTACT_POINT_ALGORITHMS);
  }
}

// The manifolds made in the loop went to the end of m_manifoldsPtr in
// whatever order the threads made them; put them in the order of their
// pairs (ranges are consecutive), as the serial loop would have, then
// release what the loop released.
void ParallelDispatcher::FileBatch(int filed_before) {
  int at = filed_before;
  for (auto& made : made_) {
    for (btPersistentManifold* m : made) {
      m->m_index1a = at;
      m_manifoldsPtr[at++] = m;
    }
    made.clear();
  }
  assert(at == m_manifoldsPtr.size());
  for (auto& released : released_) {
    for (btPersistentManifold* m : released) btCollisionDispatcher::releaseManifold(m);
    released.clear();
  }
}

void ParallelDispatcher::dispatchAllCollisionPairs(btOverlappingPairCache* pairs, const btDispatcherInfo& info,
                                                   btDispatcher* dispatcher) {
  // The base class's loop is the pairs' array in order, unless asked to
  // sort them first (m_deterministicOverlappingPairs).
  const bool plain = info.m_dispatchFunc == btDispatcherInfo::DISPATCH_DISCRETE &&
                     !info.m_deterministicOverlappingPairs &&
                     getNearCallback() == &btCollisionDispatcher::defaultNearCallback;
  const int n = pairs->getNumOverlappingPairs();
  if (!plain || pool_.Ranges(n, kMinPairs) == 1) {
    btCollisionDispatcher::dispatchAllCollisionPairs(pairs, info, dispatcher);
    return;
  }
  btBroadphasePair* array = pairs->getOverlappingPairArrayPtr();
  FindAlgorithms(array, n);
  const int ranges = pool_.Ranges(n, kMinPairs);
  made_.resize(static_cast<size_t>(ranges));
  released_.resize(static_cast<size_t>(ranges));
  const int filed_before = m_manifoldsPtr.size();
  batch_ = true;
  pool_.For(n, kMinPairs, [&](int range, int begin, int end) {
    tl_batch = {this, range};
    for (int i = begin; i < end; ++i) defaultNearCallback(array[i], *this, info);
    tl_batch = {};
  });
  batch_ = false;
  FileBatch(filed_before);
}

btPersistentManifold* ParallelDispatcher::getNewManifold(const btCollisionObject* a, const btCollisionObject* b) {
  if (!batch_) return btCollisionDispatcher::getNewManifold(a, b);
  std::lock_guard lock(mu_);
  btPersistentManifold* m = btCollisionDispatcher::getNewManifold(a, b);
  made_[static_cast<size_t>(BatchRange())].push_back(m);
  return m;
}

void ParallelDispatcher::releaseManifold(btPersistentManifold* manifold) {
  if (!batch_) {
    btCollisionDispatcher::releaseManifold(manifold);
    return;
  }
  // Released once the loop is over: releasing moves the last manifold into
  // the freed place, an order the threads would race for.
  std::lock_guard lock(mu_);
  released_[static_cast<size_t>(BatchRange())].push_back(manifold);
}

void* ParallelDispatcher::allocateCollisionAlgorithm(int size) {
  if (!batch_) return btCollisionDispatcher::allocateCollisionAlgorithm(size);
  std::lock_guard lock(mu_);
  return btCollisionDispatcher::allocateCollisionAlgorithm(size);
}

void ParallelDispatcher::freeCollisionAlgorithm(void* ptr) {
  if (!batch_) {
    btCollisionDispatcher::freeCollisionAlgorithm(ptr);
    return;
  }
  std::lock_guard lock(mu_);
  btCollisionDispatcher::freeCollisionAlgorithm(ptr);
}

ParallelWorld::ParallelWorld(ParallelDispatcher* dispatcher, btBroadphaseInterface* broadphase,
                             btConstraintSolver* solver, btCollisionConfiguration* config, WorkerPool& pool)
    : btDiscreteDynamicsWorld(dispatcher, broadphase, solver, config), pool_(pool) {}

void ParallelWorld::predictUnconstraintMotion(btScalar step) {
  const int n = m_nonStaticRigidBodies.size();
  if (n == 0) return;
  btRigidBody** bodies = &m_nonStaticRigidBodies[0];
  pool_.For(n, kMinBodies, [&](int, int begin, int end) {
    for (int i = begin; i < end; ++i) {
      btRigidBody* b = bodies[i];
      if (b->isStaticOrKinematicObject()) continue;
      b->applyDamping(step);
      b->predictIntegratedTransform(step, b->getInterpolationWorldTransform());
    }
  });
}

// btCollisionWorld::updateSingleAabb, in two halves: each box (with the
// contact threshold, and swept to the predicted pose as Bullet does for
// rigid bodies) over the pool, then the broadphase told in object order.
void ParallelWorld::updateAabbs() {
  const int n = m_collisionObjects.size();
  boxes_.resize(static_cast<size_t>(n));
  const btVector3 threshold(gContactBreakingThreshold, gContactBreakingThreshold, gContactBreakingThreshold);
  const bool swept = getDispatchInfo().m_useContinuous;
  pool_.For(n, kMinBodies, [&](int, int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const btCollisionObject* o = m_collisionObjects[i];
      Box& b = boxes_[static_cast<size_t>(i)];
      b.moved = m_forceUpdateAllAabbs || o->isActive();
      if (!b.moved) continue;
      o->getCollisionShape()->getAabb(o->getWorldTransform(), b.lo, b.hi);
      b.lo -= threshold;
      b.hi += threshold;
      if (swept && o->getInternalType() == btCollisionObject::CO_RIGID_BODY && !o->isStaticOrKinematicObject()) {
        btVector3 lo, hi;
        o->getCollisionShape()->getAabb(o->getInterpolationWorldTransform(), lo, hi);
        b.lo.setMin(lo - threshold);
        b.hi.setMax(hi + threshold);
      }
    }
  });
  for (int i = 0; i < n; ++i) {
    const Box& b = boxes_[static_cast<size_t>(i)];
    if (!b.moved) continue;
    btCollisionObject* o = m_collisionObjects[i];
    // A moving box this large is numerical trouble: taken out of the
    // simulation, as Bullet's own loop does.
    if (o->isStaticObject() || (b.hi - b.lo).length2() < btScalar(1e12)) {
      m_broadphasePairCache->setAabb(o->getBroadphaseHandle(), b.lo, b.hi, m_dispatcher1);
    } else {
      o->setActivationState(DISABLE_SIMULATION);
    }
  }
}

bool ParallelWorld::AnyContinuous() const {
  if (!getDispatchInfo().m_useContinuous) return false;
  for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) {
    if (m_nonStaticRigidBodies[i]->getCcdSquareMotionThreshold() != 0) return true;
  }
  return false;
}

void ParallelWorld::createPredictiveContacts(btScalar step) {
  const int n = m_nonStaticRigidBodies.size();
  if (n == 0 || AnyContinuous()) {
    btDiscreteDynamicsWorld::createPredictiveContacts(step);
    return;
  }
  // Without CCD this only resets each body's hit fraction and predicts its
  // motion; nothing shared is written.
  releasePredictiveContacts();
  btRigidBody** bodies = &m_nonStaticRigidBodies[0];
  pool_.For(n, kMinBodies,
            [&](int, int begin, int end) { createPredictiveContactsInternal(bodies + begin, end - begin, step); });
}

void ParallelWorld::integrateTransforms(btScalar step) {
  const int n = m_nonStaticRigidBodies.size();
  // Speculative restitution is a serial pass over the predictive manifolds;
  // CCD sweeps the world.
  if (m_applySpeculativeContactRestitution || n == 0 || AnyContinuous()) {
    btDiscreteDynamicsWorld::integrateTransforms(step);
    return;
  }
  btRigidBody** bodies = &m_nonStaticRigidBodies[0];
  pool_.For(n, kMinBodies,
            [&](int, int begin, int end) { integrateTransformsInternal(bodies + begin, end - begin, step); });
}

}  // namespace flotilla::world
