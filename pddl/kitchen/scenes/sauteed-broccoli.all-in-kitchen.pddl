; Scene `all-in-kitchen` for the recipe `sauteed-broccoli`. Broccoli boiled, then sauteed in butter; the pot already holds water.
; In this scene everything the recipe needs stands on the worktop (the kitchen spot) and
; the robot fetches it.
; A scene is the kitchen before cooking, as a PDDL problem without a goal: the objects
; besides the domain's constants, and the facts that hold (all others are false). The
; robot starts at the stove with both arms free, the tap closed and both burners off;
; the cooktop has a burner under the pot and one under the frying pan (has-burner).
; The recipe's functions give the goals; new target states they name are added as
; objects. Copy this file and edit it to describe another kitchen.
(define (problem sauteed-broccoli-all-in-kitchen)
  (:domain kitchen)
  (:objects
    broccoli butter - ingredient
    small-bowl - vessel
    spatula - tool
    boiled-water three-minutes melt twenty-seconds - state)
  (:init
    (robot-at stove) (arm-free arm1) (arm-free arm2)
    (has-burner pot) (has-burner frying-pan)
    (in water pot)
    (in butter small-bowl)
    (at small-bowl kitchen)
    (at broccoli kitchen)
    (at frying-pan kitchen)
    (at pot kitchen)
    (at spatula kitchen)))
