; One key, two locked doors: each door is reachable on its own, never both.
(define (problem one-key-two-doors)
  (:domain one-way)
  (:objects hall left right - room k - key)
  (:init (at hall) (key-at k hall)
         (locked hall left) (locked left hall) (door left hall)
         (locked hall right) (door right hall)
         (fits k hall left) (fits k hall right))
  (:goal (and (door hall left) (door hall right))))
