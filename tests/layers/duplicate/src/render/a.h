/* a: one name in two folders. */
