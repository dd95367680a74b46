// Bullet's discrete dynamics world with its per-pair and per-body loops
// shared out over a WorkerPool: the narrowphase (each overlapping pair's
// contact points), the prediction of unconstrained motion and the
// integration of transforms. The broadphase and the constraint solver stay
// on the calling thread.
//
// Why not Bullet's own btDiscreteDynamicsWorldMt: Debian's Bullet is built
// without BT_THREADSAFE, so its task scheduler is absent
// (btCreateDefaultTaskScheduler() returns null) and btParallelFor runs its
// loops one after another. These classes do what the Mt world does, on our
// own threads, and keep Bullet's serial order wherever an order is visible
// (new contact manifolds are filed in the order of their pairs), so that a
// world steps the same, bit for bit, on any number of threads and as a
// plain btDiscreteDynamicsWorld does.
#pragma once

#include <btBulletDynamicsCommon.h>

#include <mutex>
#include <vector>

#include "world/worker_pool.h"

namespace flotilla::world {

// A collision dispatcher whose narrowphase runs over the pool. Discrete
// collision with the default near callback only; anything else (continuous
// queries, a custom callback) is dispatched serially by the base class.
class ParallelDispatcher : public btCollisionDispatcher {
 public:
  ParallelDispatcher(btCollisionConfiguration* config, WorkerPool& pool);

  void dispatchAllCollisionPairs(btOverlappingPairCache* pairs, const btDispatcherInfo& info,
                                 btDispatcher* dispatcher) override;
  btPersistentManifold* getNewManifold(const btCollisionObject* a, const btCollisionObject* b) override;
  void releaseManifold(btPersistentManifold* manifold) override;
  void* allocateCollisionAlgorithm(int size) override;
  void freeCollisionAlgorithm(void* ptr) override;

 private:
  void FindAlgorithms(btBroadphasePair* pairs, int n);
  void FileBatch(int filed_before);
  int BatchRange() const;

  WorkerPool& pool_;
  bool batch_ = false;  // inside the parallel loop
  std::mutex mu_;       // Bullet's pools are not thread-safe in this build
  // By range of the parallel loop: manifolds made and released there, in
  // the order of that range's pairs.
  std::vector<std::vector<btPersistentManifold*>> made_, released_;
};

// The dynamics world: the prediction of motion, the predictive contacts,
// the bounding boxes (the broadphase is then told of them in order) and the
// integration over the pool (per body, as Bullet's Mt world does), the rest
// as its base. Continuous collision (a body with a CCD motion
// threshold) touches shared state: then those loops run serially.
class ParallelWorld : public btDiscreteDynamicsWorld {
 public:
  ParallelWorld(ParallelDispatcher* dispatcher, btBroadphaseInterface* broadphase, btConstraintSolver* solver,
                btCollisionConfiguration* config, WorkerPool& pool);

  void updateAabbs() override;

 protected:
  void predictUnconstraintMotion(btScalar step) override;
  void createPredictiveContacts(btScalar step) override;
  void integrateTransforms(btScalar step) override;

 private:
  bool AnyContinuous() const;

  struct Box {
    btVector3 lo, hi;
    bool moved = false;  // active (or every box forced): the broadphase is told
  };
  WorkerPool& pool_;
  std::vector<Box> boxes_;  // by collision object, this step's
};

}  // namespace flotilla::world
