; The treasury has no door at all: not even relaxed reachability gets there.
(define (problem no-way-in)
  (:domain one-way)
  (:objects hall vault treasury - room k - key)
  (:init (at hall) (door hall vault) (door vault hall) (key-at k hall))
  (:goal (at treasury)))
