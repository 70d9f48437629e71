//! Discrete dynamic movement primitives with frame-independent generalisation (paper §II),
//! stroke demos in board mm, and skills (a character's strokes and pen-up moves).
