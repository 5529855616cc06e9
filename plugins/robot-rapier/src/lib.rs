//! rapier-simulated Panda and Sawyer backends with contact scenes.
