; Scene `person-set` for the recipe `sunny-side-up`. Sunny-side up fried in salad oil.
; In this scene the operator has put what the recipe needs where it is used (at the stove,
; or on the worktop for mixing), so plans are short.
; A scene is the kitchen before cooking, as a PDDL problem without a goal: the objects
; besides the domain's constants, and the facts that hold (all others are false). The
; robot starts at the stove with both arms free, the tap closed and both burners off;
; the cooktop has a burner under the pot and one under the frying pan (has-burner).
; The recipe's functions give the goals; new target states they name are added as
; objects. Copy this file and edit it to describe another kitchen.
(define (problem sunny-side-up-person-set)
  (:domain kitchen)
  (:objects
    salad-oil egg - ingredient
    bowl - vessel
    thirty-seconds cooked-egg - state)
  (:init
    (robot-at stove) (arm-free arm1) (arm-free arm2)
    (has-burner pot) (has-burner frying-pan)
    (at salad-oil stove)
    (in egg bowl)
    (at bowl stove)
    (at frying-pan stove)))
