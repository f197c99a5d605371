/* high: a scene-layer header. */
