from densetnt.cli import main

main()
